# State of one finite state machine of the stack after a tick (pico_stack.frames.FsmStatus).
builtin_interfaces/Time stamp
string machine
string state
# The event that moved the machine this tick; has_event is false when nothing fired.
bool has_event
string event
