"""The iRobot Open Interface over (Bluetooth) serial: codec, kinematics and the driver node."""
