# What one step of the stack took (pico_stack.timing.StepTiming): measured wall time, not part of
# the stack's deterministic output (excluded from --check and from the default diff).
builtin_interfaces/Time stamp
# wall time of the whole step [ns]
int64 total_ns
# the stack's timed components in the order of a step, and the wall time of each this tick [ns]
# (0 for a component the step did not call)
string[] components
int64[] component_ns
# simulated time the lockstep driver charged for the step under the run's compute-time model
# (the log's pico_run metadata field compute_time); 0 under "none" [ns]
int64 cost_ns
