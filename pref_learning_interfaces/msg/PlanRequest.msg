# Weights to plan for: one path per row of weights (ComputePaths.srv request, as a message).

string request_id
string[] feature_names      # the learner's feature names; a planner refuses other names
uint32 rows                 # number of weight vectors
float64[] weights           # rows x len(feature_names), row-major
