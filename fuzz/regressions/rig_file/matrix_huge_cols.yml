%YAML:1.0
---
image_width: 160
image_height: 120
baseline_m: 0.0
hfov_deg: 57.
vfov_deg: 41.
camera_height_m: 1.2
alpha_model: !!opencv-matrix
   rows: 1
   cols:ÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚÚ 2
   dt: d
   data: [ 0.356, -28.3 ]
beta_mo'el: !!opencv-matrix
   rows: 1
   cols: 2
   dt: d
   data: [ -0.341, 20.3 ]
