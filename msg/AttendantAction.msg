# What an attendant did on the web page (attendant_web) and what came of it, as in its log file.
Header header          # stamp: ROS time of the answer
string time            # wall clock of the answer, ISO 8601 (UTC)
string user
string action          # login, logout, pause, resume, stop, refilled, recover
bool success
string message         # the service's answer, or why the action was refused
string client          # the browser's network address
