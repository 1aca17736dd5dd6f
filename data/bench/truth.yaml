description: ground truth of the synthetic bench trials (Eq. 12, I in A)
generator: data/bench/make_bench_data.py
encoder_counts_per_rev: 16384
motor_torque_constant_n_m_per_a: 0.0369
joints:
  knee:
    inertia: 0.787
    viscous: 5.375
    coulomb: 2.852
    torque_constant: 5.904
    gear_ratio: 160
    sampling:
      dt_s: 0.002
      jitter_s: 0.0001
    duration_s: 10.0
    peak_speed_rad_s: 2.0
    current_noise_sd_a: 0.15
    current_drift_sd_a: 0.1
    current_lsb_a: 0.01
    angle_lsb_rad: 0.0003834951969714103
    seed: 301
    files:
    - file: knee_trial1.csv
      sha256: f47ec40ffd3990ceab7de132c1448b3dd5f76b14eab08e10e64431535692771a
      samples: 5001
    - file: knee_trial2.csv
      sha256: 00e746b60ee5e8cbd907239dabfd57dae197135107e9d1ca1a106dd740b32f46
      samples: 5001
    - file: knee_trial3.csv
      sha256: bd05a96636157d668bb9a49517a20d3d2d8899d61b30bda7d195cfe79faab9e5
      samples: 5001
    - file: knee_trial4.csv
      sha256: b98af78bcc7264c364835d520d99349338d5bcb7bb2cca6ad3d28583d37a9b9e
      samples: 5001
    - file: knee_trial5.csv
      sha256: 294077eb264c3c449f4add76dee87f863c09803825d6d0a62c7edcc98727f629
      samples: 5001
  ankle_pitch:
    inertia: 0.52
    viscous: 3.9
    coulomb: 2.1
    torque_constant: 4.428
    gear_ratio: 120
    sampling:
      dt_s:
      - 0.01
      - 0.012
      jitter_s: 0.0
    duration_s: 40.0
    peak_speed_rad_s: 1.5
    current_noise_sd_a: 0.1
    current_drift_sd_a: 0.08
    current_lsb_a: 0.001
    angle_lsb_rad: 0.0003834951969714103
    seed: 302
    files:
    - file: ankle_pitch_trial1.csv
      sha256: 3276bf6ede43fae46b519a420e5ccc0ab8c2b33fdd06cd44834188c64f186c1d
      samples: 3625
    - file: ankle_pitch_trial2.csv
      sha256: cee79c086a6508c82fe2e543295478e1fda6ce0e2c22bb07171212ef77f1a532
      samples: 3631
    - file: ankle_pitch_trial3.csv
      sha256: 271af66dbb17838f735b1409f54177e360980068f5ace4b60114e6f1241899cb
      samples: 3633
    - file: ankle_pitch_trial4.csv
      sha256: 64383e0c7fee81bc671555c91a4888804905a0ffb8889ce1539964e83b56827b
      samples: 3633
    - file: ankle_pitch_trial5.csv
      sha256: fb3ad36f0a57b2a89731f774f5f5baa831ea369b22b707630f64c009a428949e
      samples: 3650
