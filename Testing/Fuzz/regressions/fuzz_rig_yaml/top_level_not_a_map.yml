%YAML:1.0
---
# The rig of Wang, Zhong & Zhu 2022 (eq. 24-28): two HIKROBOT MV-CA013-21UM, 1280x1024, 8 mm lenses.
# The paper prints R_rl %YAML:1.0
---
# The rig of Wang, Zhong & Zhu and T_rl in the left_from_2022 (er