# The learner's state, as query/status says it in YAML (GetStatus.srv and query/status_typed).

string STATE_BUILDING=building
string STATE_ASKING=asking
string STATE_DONE=done
string STATE_WAITING=waiting
string STATE_FAILED=failed

string state                # one of the STATE_* values
bool has_query              # a query is open (query_id is valid)
uint32 query_id
uint32 iteration            # answers taken
uint32 max_iterations
float64 stop_threshold
float64 open_regret         # the open query's regret (0 when none is open)
bool equal_answers          # whether "about the same" (same) is taken as an answer
uint32 accepted             # answers (and undos) accepted since start
uint32 rejected             # inputs rejected since start
string last                 # what happened last (accepted 3:A, rejected answer ..., ...)
string reason               # why the session stopped, failed or waits ('' otherwise)
string[] feature_names
float64[] estimate          # the current weight estimate (empty before the first answer)
