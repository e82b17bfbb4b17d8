# A planner's paths for a PlanRequest: one path and feature vector per weight row.

string request_id
string planner              # the planner's name
string error                # '' on success; otherwise why no paths were planned
string[] feature_names
nav_msgs/Path[] paths       # one per weight row
float64[] features          # rows x len(feature_names), row-major
