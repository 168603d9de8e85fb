#pragma once
// The carry API's response schemas for GET /api/openapi.json (components.schemas), in
// OpenAPI 3.0's dialect. They state what a client may rely on: members a client needs are
// required, with their types; objects stay open (additionalProperties), as the API only
// adds members within v1 (README "Compatibility").

namespace cocarry::server {

class Router;

// Adds Task, TaskList, Experiment, ExperimentList, CarryRequest, ExperimentRequest,
// Parcours, ParcoursUpload, ParcoursList, ParcoursStored, Telemetry, Surfels, SurfelAssociations,
// ApiSchema, RobotDescription and Png to the router's components.
void add_carry_schemas(Router& router);

}  // namespace cocarry::server
