# One query of the learner: two paths to compare, and how to answer it.
# Published latched on query/typed beside query/path_a, query/path_b, query/features and
# query/summary (same content, one message).

uint32 id                   # the query id an answer names (Answer.srv query_id)
uint32 iteration            # answers taken before this query
uint32 max_iterations       # the session's question budget
nav_msgs/Path path_a
nav_msgs/Path path_b
string[] feature_names      # names of the feature vectors' entries
float64[] features_a
float64[] features_b
string[] differs            # feature names whose values differ (rounded to 3 decimals)
string[] allowed_answers    # the choices Answer.srv takes now: A, B and (if taken) same
