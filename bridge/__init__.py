"""Links to the outside world: the MAVLink vehicle (``bridge.mavlink``); motion-capture input and
servo output later (issue 13)."""
