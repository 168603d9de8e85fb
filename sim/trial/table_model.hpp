#pragma once
// The default table model and where it comes from. Learned the paper's way (section
// V.B.2): rendered views of the table standing on the floor with a checkerboard marker
// beside it; each view's camera pose comes from the marker (core's ModelLearner:
// findChessboardCorners + cornerSubPix + solvePnP), the table is segmented by its
// footprint (a convex hull in the marker plane) and a height range, the views are fused
// into one surfel map in the table frame, and SIFT features are attached to 3D points.
// The renderer's ground truth only scores the estimated camera poses.
//
// The model is stored in a file (format: core/perception/object_model.hpp); its owner
// (TableModelCache) loads it from there, or learns and saves it when the file does not
// exist yet, and passes it to every trial that uses it.

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/perception/object_model.hpp"
#include "hw/robot/urdf_loader.hpp"
#include "sim/world/table_description.hpp"

namespace cocarry::sim {

struct TableModelLearningParams {
  // The table to learn, as its user describes it: the training room stands it beside the
  // marker, and the hull the user would draw around it is its footprint. Views, marker and
  // view target below are for the paper's 1 m table and move out with a longer one.
  TableDescription table;
  int views = 24;               // training views at 640x480, 1..64
  std::uint64_t seed = 7;       // the rendered views' sensor noise
  int features_per_view = 500;  // SIFT features per view and resolution, at most
  // The marker: 5 x 4 inner corners like the paper's, but 8 cm squares instead of 3.65 cm:
  // from the views' 1.6-2.5 m at 640x480 and a slant view onto the floor, 3.65 cm squares
  // span 3-6 pixels and OpenCV does not find the grid reliably.
  double marker_square_m = 0.08;
  // The marker's first inner corner on the floor, in the table frame's x, y [m], and its
  // yaw [rad]: in front of the table's -x end, turned so that the views see it whole.
  Eigen::Vector2d marker_origin_table_m{-1.05, -0.15};
  double marker_yaw_rad = 0.0;
  // The views lie on an arc around the table from..to [rad] (table frame, 0 = +x,
  // counter-clockwise), where the table does not hide the marker.
  double arc_from_rad = 0.45 * 3.141592653589793, arc_to_rad = 1.55 * 3.141592653589793;
  // View k is distances_m[k % n_d] from the table's centre and heights_m[(k / n_d) % n_h]
  // above the floor [m]: where the robot's head sees the table from.
  std::vector<double> distances_m = {1.6, 1.9};
  std::vector<double> heights_m = {1.2, 1.6};
  // The point the views look at, in the table frame [m]: between the table and the marker,
  // so that each view sees both.
  Eigen::Vector3d view_target_table_m{-0.4, 0.0, -0.45};
  // Checked before each view: when set, learning stops with std::runtime_error (a
  // server shutting down does not wait for it). Not owned; may be null.
  const std::atomic<bool>* cancel = nullptr;
};

// One training view, scored against the renderer's ground truth.
struct TrainingViewReport {
  bool board_found = false;
  double position_error_m = 0;  // |estimated - true| camera position in the board frame
  double angle_error_rad = 0;   // angle of the rotation between estimated and true pose
  // What the pose error does to the model: the largest displacement of a corner of the
  // table's bounding box mapped with the estimated instead of the true pose.
  double table_error_m = 0;
  int object_points = 0;  // segmented points fused from the 640x480 frame
  int features = 0;       // SIFT features from the 640, 320 and 160 px frames
};

struct TableModelLearning {
  ObjectModel model;
  std::vector<TrainingViewReport> views;
};

// Renders the training views and learns the model (the robot description builds the
// training world; its robot is not rendered). Throws std::invalid_argument for bad
// parameters and std::runtime_error when the marker is found in fewer than 3 views or
// learning is canceled.
TableModelLearning learn_table_model(const hw::RobotDescription& robot,
                                     const TableModelLearningParams& params = {});

// Where a model came from, for the log.
struct TableModelSource {
  bool loaded = false;     // false: learned
  bool saved = false;      // learned and written to the file
  std::string file;        // empty when there is none
  std::string save_error;  // why saving failed (the model is still used)
  double seconds = 0;      // wall time to load or learn
};

// Saves under a temporary name next to path, then renames it to path: a reader (or a
// process learning at the same first start) only ever sees whole files. Creates the
// directory. Throws std::runtime_error naming the file on failure (nothing left behind).
void save_table_model(const ObjectModel& model, const std::string& path);

// Loads path if it exists, otherwise learns the described table with default parameters
// (and `cancel`) and saves it there (save_table_model). Throws std::runtime_error naming
// the file when it cannot be read or is not a valid model.
ObjectModel load_or_learn_table_model(const hw::RobotDescription& robot, const std::string& path,
                                      TableModelSource* source = nullptr,
                                      const std::atomic<bool>* cancel = nullptr,
                                      const TableDescription& table = {});

// The robot's table models, one per table description, each learned or loaded once and
// shared read-only by every trial that uses it; its owner (a server, a command) passes them
// to the trials explicitly. Thread-safe: the first caller of model(d) loads or learns d's
// model, later callers for d wait for it (other descriptions learn meanwhile).
class TableModelCache {
 public:
  // file: where the default (paper's) table's model is kept, loaded when it exists,
  // otherwise learned and saved there; other tables' models are kept beside it, in
  // models/<table_description_key>.bin. nullopt: learned in memory, nothing saved.
  TableModelCache(std::shared_ptr<const hw::RobotDescription> robot, std::optional<std::string> file);

  // The described table's model, loaded or learned at the first call. Throws
  // std::runtime_error when the file is not a valid model or learning failed or was
  // canceled (a later call tries again).
  std::shared_ptr<const ObjectModel> model(const TableDescription& table = {});
  // The model if model(table) has produced it already, else nullptr; never blocks.
  std::shared_ptr<const ObjectModel> model_if_ready(const TableDescription& table = {}) const;
  // Stops a learning in progress (at its next view) and every later one: for shutdown.
  void cancel() { cancel_ = true; }

  // The default table's file.
  const std::optional<std::string>& file() const { return file_; }
  // Where the described table's model is kept (nullopt: in memory only).
  std::optional<std::string> file_of(const TableDescription& table) const;
  TableModelSource source(const TableDescription& table = {}) const;  // valid once model_if_ready()

 private:
  struct Entry {
    std::mutex learning;  // held while loading or learning
    std::shared_ptr<const ObjectModel> model;  // guarded by the cache's mutex_
    TableModelSource source;
  };
  Entry& entry(const TableDescription& table);

  std::shared_ptr<const hw::RobotDescription> robot_;
  std::optional<std::string> file_;
  std::atomic<bool> cancel_{false};
  mutable std::mutex mutex_;
  std::map<std::string, std::unique_ptr<Entry>> entries_;  // by table_description_key
};

}  // namespace cocarry::sim
