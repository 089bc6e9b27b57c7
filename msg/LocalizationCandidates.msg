# The ranked (x, y, yaw) candidates of the wall localiser, best first.
Header header
LocalizationCandidate[] candidates
bool confirmed                     # the operator (or the unattended start) chose one
int32 chosen                       # index of the chosen candidate, -1 before confirmation
string text
