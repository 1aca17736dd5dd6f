schema: toeid/gait/1
# The paper's walking experiment (§6.3): 0.40 m stride, 10° heel-off, 10° heel-strike.
# Where the paper gives no value, data/gaits/README.md says where each one comes from.
# D_c is Eq. 3's: the distance between the feet in double support (a steady swing moves a foot 2·D_c).
name: paper_experiment
stride_length: 0.40             # D_c [m], paper §6.3
cycle_time: 1.6                 # T_c [s]
double_support_time: 0.64       # T_d [s] = 0.4·T_c
swing_peak_time: 0.48           # T_sm [s] after the start of SS (middle of SS)
heel_rotation_end: 0.16         # T_dm1 [s] after the start of DS
toe_rotation_start: 0.32        # T_dm2 [s] after the start of DS
ankle_lift: 0.05                # Z_am [m]
swing_pitch_deg: 0.0            # Q_fm [deg]
heel_off_deg: 10.0              # Q_fb [deg], paper §6.3
heel_strike_deg: 10.0           # Q_ff [deg], paper §6.4
pelvis_behind_at_ss_start: 0.10 # X_sd [m]
pelvis_ahead_at_ss_end: 0.02    # X_ed [m]
pelvis_sway_max: 0.09           # Y_pl,max [m]
pelvis_sway_ds: 0.07            # Y_pl,d [m]
pelvis_height_max: 0.86         # Z_pl,max [m]
pelvis_height_min: 0.85         # Z_pl,min [m]
ankle_spacing: 0.23             # L_pl [m] = hip yaw spacing (2 × 0.115 m)
steps: 4
start_time: 1.0                 # standing before the first step [s]
stop_time: 1.0                  # standing after the last step [s]
dt: 0.001                       # [s]
