"""The twin as a MAVLink vehicle (pymavlink, MAVLink 2): links, the vehicle's protocol and its
guidance.  ``twin sitl`` (twin/flights/sitl.py) runs it on the twin's clock."""
