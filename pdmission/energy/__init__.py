"""The energy-model base class and the move profile and timing every model shares."""
