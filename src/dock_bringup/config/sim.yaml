# Parameters of the simulated graphs (sim.launch.xml, serial_sim.launch.xml).
# Node names are the nodes' own (sim, perception, learner, driver), in any namespace;
# `ros2 param describe /learner <name>` tells what each means and allows.
/**/sim:
  ros__parameters:
    camera_rate_hz: 10.0
    square_size_m: 0.2
    noise_std: 4.0
/**/perception:
  ros__parameters:
    estimator: geometric
    square_size_m: 0.2
/**/learner:
  ros__parameters:
    # On sim time (3x real time in make demo) a loaded machine stretches the gap between
    # an image and its observation: 2 simulated seconds are 0.67 s of wall time there.
    obs_timeout_s: 2.0
    eval_every: 5
    eval_trials: 10
