# Something the simulator observed (pico_replay.run.records.SimEvent), logged with the tick after it.
builtin_interfaces/Time stamp
# one of: collision, door_request, door_opening, object_started, escaped, cabinet_reached, time_limit
string kind
string detail
