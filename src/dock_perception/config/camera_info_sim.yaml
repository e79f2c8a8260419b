image_width: 640
image_height: 480
camera_name: dock_sim
camera_matrix:
  rows: 3
  cols: 3
  data: [180.0, 0.0, 319.5, 0.0, 180.0, 239.5, 0.0, 0.0, 1.0]
distortion_model: equidistant
distortion_coefficients:
  rows: 1
  cols: 4
  data: [0.0, 0.0, 0.0, 0.0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
projection_matrix:
  rows: 3
  cols: 4
  data: [180.0, 0.0, 319.5, 0.0, 0.0, 180.0, 239.5, 0.0, 0.0, 0.0, 1.0, 0.0]
