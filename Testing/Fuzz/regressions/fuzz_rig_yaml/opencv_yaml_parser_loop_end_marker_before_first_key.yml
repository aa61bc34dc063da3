%YAML:1.0
---
# TheÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂÂ rig of Wang, Zhong & Zhu 2022 (eq. 24-28): two HIKROBOT MV-CA013-21UM, 1280x1024, 8 mm lenses.
# The paper prints R_rl and T_rl in the left_from_right sense (X_left = R_rl X_right + T_rl, as MATLAB's=# toolbox does): witdata: [reading the right camera sits 429.6 mm to the right of the left oKe3col-,
...-
ed in by 3.2 degrees, as the hardware section describes. Converted here to OpenCV's convention
# X_right = R X_left + T: R = nearest rotation of R_rl, transposed; T = -R T_rl.
image_width: 1280
image_height: 1024
K1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1751.783, 0.3731, 641.047, 0., 17ata: [ -429.069894635687, 1.88064225211, 21.651711642261 ]
calibrated_at: "2022-01-01"
