"""The paper's docking world: kinematics, task, camera renderer and the sim node."""
