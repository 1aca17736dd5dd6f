schema: toeid/robot/1
# A SURENA-III-class biped with passive toe joints; every number's source is in README.md.
name: surena3_like
urdf: surena3_like.urdf   # relative to this file
toe:
  stiffness: 0.6938       # K [N·m/rad], paper §2
  damping: 0.0004         # C [N·m·s/rad], paper §2
  rest_angle: 0.0         # toe angle with the spring relaxed [rad] (flat toe)
foot:
  ankle_height: 0.112     # L_an [m]
  ankle_to_toe_joint: 0.08  # L_af [m]
  ankle_to_heel: 0.10     # L_ab [m]
  toe_length: 0.07        # toe joint to the sole tip [m]
  sole_width: 0.16        # [m]
frames:                   # contact frames in the URDF; {side} is r or l
  sole: "{side}_sole"
  toe: "{side}_toe_contact"
  heel: "{side}_heel"
  tip: "{side}_tip"
# Joint range [rad]; actuator peak torque [N·m] and no-load speed [rad/s].
# A generic name (knee) applies to both legs; an exact name (r_knee) wins over it.
limits:
  hip_yaw:     {lower: -0.7854, upper: 0.7854, peak_torque: 150.0, max_speed: 6.0}   # ±45°
  hip_roll:    {lower: -0.5236, upper: 0.5236, peak_torque: 300.0, max_speed: 6.0}   # ±30°
  hip_pitch:   {lower: -1.7453, upper: 0.7854, peak_torque: 300.0, max_speed: 8.0}   # -100°..45°
  knee:        {lower: 0.0,     upper: 2.2689, peak_torque: 350.0, max_speed: 8.0}   # 0..130°
  ankle_pitch: {lower: -1.0472, upper: 0.8727, peak_torque: 300.0, max_speed: 8.0}   # -60°..50°
  ankle_roll:  {lower: -0.5236, upper: 0.5236, peak_torque: 200.0, max_speed: 6.0}   # ±30°
  toe:         {lower: -0.7854, upper: 0.5236}   # passive: -45°..30°, no actuator limits
