%YAML:1.0
---
image_width: 160
image_height: 120
baseline_m: .nan
hfov_deg: 57.
vfov_deg: 41.
