%YAML:1.0
---
image_width: 160
image_height: 120
baseline_m: 0.5
hfov_deg: 57.
vfov_deg: 41.
alpha_poly: !!opencv-matrix
   rows: 2
   cols: 1
   dt: d
   data: [ 0., 28.5 ]
beta_poly: !!opencv-matrix
   rows: 1
   cols: 2
   dt: d
   data: [ 0., -20.5 ]
range_models: !!opencv-matrix
   rows: 2
   cols: 6
   dt: d
   data: [ 0., 5., 0.356, -28.3, -0.341, 20.3, 5., 100., 0.356, -28.3, -0.341, 20.3 ]
