"""The maps, scenarios and waypoint graphs bundled with pico-replay, installed as the package data
of ``pico_replay.maps`` (see :mod:`pico_replay.bundled`). This folder holds data only."""
