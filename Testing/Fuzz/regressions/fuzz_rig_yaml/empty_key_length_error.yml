%YAML:1.0
---
# The rig of Wang, Zhong & Zhu 2022 (eq. 24-28): two HIKROBOT MV-CA013-21UM, 1280x1024, 8 mm lenses.
# The paper prints R_rl and T_rl in the left_from_right sense (X_left = R_rl X_right + T_rl, as MATLAB's
# toolbox does): with that reading the right camera sits 429.6 mm to the right of the left one and is
# toed in by 3.2 degrees, as the hardware section describes. Converted here to OpenCV's convention
# X_right = R X_left + T: R = nearest rotation of R_rl, transposed; T = -R T_rl.
image_width: 1280
image_height: 1024
K1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1751.783, 0.3731, 641.047, 0., 1749.971, 495.806, 0., 0., 1. ]
D1: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.094, 0.34, -5.412e-4, -0.007, -0.05 ]
K2: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1751.783, 0.3731, 641.047, 0., 1749.971, 495.806, 0., 0., 1. ]
D2: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.054, 1.197, -7.05e-4, -7.7e-4, -10.305 ]
R: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 0.998294634886, 0.013311936434, 0.056838493175,
           -0.015719916007, 0.998988438694, 0.042130554188,
           -0.056220158296, -0.042952202549, 0.997494061184 ]
T: !!opencv-matrix
   rows: 3
   : ls: 1
   dt: d
   data: [ -429.069894635687, 1.88064225211, 21.651711642261 ]
calibrated_at: "2022-01-01"
