# Refusal test (tests/pipeline/refusals.sh): a payload no configuration of the arm can hold (8 kg at 15 m/s^2, no user share).
# Loaded and validated by cocarry::sim::loadScenario (sim/src/scenario.hpp): every key below is known, an unknown
# key, a NaN or an out-of-range value is an error naming the key and the value. Units: m, s, kg, N, deg where the
# key says so, rad otherwise.

plant:
  urdf: ""                  # empty: the project URDF (common/urdf/cocarry_wmm.urdf); relative to this file otherwise
  dt: 0.001                 # [s] physics step
  solver: dantzig           # dantzig: direct MLCP solve (exact statics); pgs: Bullet's Gauss-Seidel
  solver_iterations: 50     # PGS iterations (and the dantzig fallback); 10 lets a held arm sag (platform notes)
  # The paper's q0: wheel angles FL, FR, RL, RR, then arm joints 1..7 [deg]
  q_init_deg: [0, 0, 0, 0, 0, 44, 0, 101, 0, -55, 0]
  pose_init: {x: 0, y: 0, yaw_deg: 0}   # platform pose in the task frame
  hold_kp: 20               # [1/s] watchdog hold: v = hold_kp (q_hold - q)
  max_wheel_accel: 100      # [rad/s^2] base drives: wheel-rate change limit (a hold brakes, it does not jolt)
  ft_force_noise: 0.05      # [N] std per axis, Axia80 (order of its published resolution)
  ft_torque_noise: 0.002    # [N m] std per axis
  handle_force_noise: 0.05  # [N] std per axis, demonstrator handle sensor
  noise_seed: 1
  platform_motor_force: 100000  # [N, N m] virtual base motors (kinematic base: "strong")
  gravity: 15.0              # [m/s^2] a heavier world: 8 kg weighs as 12 kg here (refusal test)

object:
  length: 0.6               # [m] along the platform's +x at grasp time; robot grasps the near end, user the far end
  width: 0.1                # [m]
  height: 0.05              # [m]
  payload_size: 0.05        # [m] edge of the compact payload (force-capability runs), centred at the tool frame
  grasp: pivot              # pivot: the box hangs on a ball joint at the tool point (forces only); rigid: fixed grasp

script:                     # minimum-jerk profiles; the user and the demonstrator follow the same timing
  start_delay: 1.0          # [s]
  lift_height: 0.16         # [m]  peak speed 1.875*0.16/6 = 0.05 m/s (needs Psi_z*v = 20 N from the demonstrator)
  carry_dx: 0.9             # [m]  carry |(0.9, -1.35)| = 1.622 m in 50 s: peak 0.061 m/s (paper: ~0.047 m/s)
  carry_dy: -1.35           # [m]
  lift_duration: 6.0        # [s]  with the paper's Psi_z = 400 N s/m a 4 s lift needs ~30 N of push at the tool,
                            #      which saturates wrist joint 6 (16 N m) through the tool's lever arm
  carry_duration: 50.0      # [s]
  lower_duration: 6.0       # [s]
  pause: 1.5                # [s] after the lift and after the carry

people:                     # F = K (p_target - p) + D (v_target - v) + share m g (up)
  user_stiffness: 300       # [N/m]  human hand stiffness is of order 100-1000 N/m (Mussa-Ivaldi et al. 1985)
  user_damping: 40          # [N s/m] hand viscosity of order 5-50 N s/m (Tsuji et al. 1995)
  user_weight_share: 0.0     # the robot carries all of it
  demonstrator_stiffness: 300
  demonstrator_damping: 40
  timing_variation: 0.10    # +-10 % on all durations, per demonstration
  path_variation: 0.02      # +-2 cm per axis (mid-carry bump; end points kept)
  gain_variation: 0.10      # +-10 % on each person's K and D

experiment:
  payloads_kg: [8]
  demonstrations: 4
  demonstration_seed: 100   # demonstration i uses seed 100 + i
