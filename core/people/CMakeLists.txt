# Person awareness: scan segmentation, leg / trunk detection, person tracking, and the
# carry task's start condition (issue 9).
cocarry_core_component(people segments.cpp detection.cpp person_tracker.cpp partner_region.cpp DEPS devices)
