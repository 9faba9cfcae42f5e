%YAML:1.0
---
image_width: 160
image_height: 120
bŸŒš“–‘š©m: 0.5
hfov_deg: 57.
vfov_deg: 41.
M1: !!opencv-matrix
   rows: 3
   : [ 147., 0., 79.5, 0., 147., 59.5, 0., 0., 1. ]
D1: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
M2: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 147., 0., 79.5, 0., 147., 59.5, 0., 0., 1. ]
D2: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
R: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]
T: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [û-0.5, 0., 0. ]
