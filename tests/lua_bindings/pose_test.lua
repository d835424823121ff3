-- Pose tasks from Lua (run by ctest through osclab_lua_test): the SO(3) functions against their
-- closed forms, a pose trajectory's ends, the orientation-error and direction options of the
-- built-in operational-space controller on the arms after real ones, and the messages for bad input.

local function check(cond, ...)
  if not cond then error(string.format(...), 2) end
end

local function rot_z(a)
  local c, s = math.cos(a), math.sin(a)
  return mat{{c, -s, 0}, {s, c, 0}, {0, 0, 1}}
end

-- exp of a rotation vector about z is rot_z; log undoes it; slerp halfway halves the angle.
do
  local R = osclab.exp_map{0, 0, 0.7}
  check((R - rot_z(0.7)):norm() < 1e-15, "exp_map{0,0,0.7} = %s", tostring(R))
  check((osclab.log_map(rot_z(2.5)) - vec{0, 0, 2.5}):norm() < 1e-14, "log_map of rot_z(2.5)")
  check((osclab.slerp(rot_z(0.2), rot_z(1.0), 0.5) - rot_z(0.6)):norm() < 1e-14, "slerp halfway")
  local rpy = osclab.euler_zyx(rot_z(0.4))
  check((rpy - vec{0, 0, 0.4}):norm() < 1e-15, "euler_zyx of rot_z(0.4) = %s", tostring(rpy))
  -- The three errors agree to first order near the identity and differ past +-pi (wrap-around).
  local small = osclab.exp_map{0.01, -0.02, 0.015}
  local ev = osclab.orientation_error(small, mat.identity(3))
  local eq = osclab.orientation_error(small, mat.identity(3), "quaternion")
  check((ev - vec{0.01, -0.02, 0.015}):norm() < 1e-15, "rotation vector error %s", tostring(ev))
  check((ev - eq):norm() < 1e-5, "quaternion error %s against %s", tostring(eq), tostring(ev))
  local ee = osclab.orientation_error(rot_z(3.0), rot_z(-3.0), "euler_zyx")
  local er = osclab.orientation_error(rot_z(3.0), rot_z(-3.0))
  check(math.abs(ee[3] - 6.0) < 1e-12, "Euler difference the long way round: %s", tostring(ee))
  check(math.abs(er[3] - (6.0 - 2 * math.pi)) < 1e-12, "rotation vector the short way: %s", tostring(er))
end

-- A pose trajectory starts at (path start, from) and ends at (path end, to).
do
  local line = osclab.straight_line{ from = {0.4, 0, 0.5}, to = {0.3, 0.2, 0.4}, duration = 2 }
  local pose = osclab.pose_trajectory{ path = line, from = rot_z(0), to = rot_z(1.2), duration = 1.5 }
  local p0, p1 = pose:at(0), pose:at(2)   -- positions (velocity and acceleration follow)
  check((p0 - vec{0.4, 0, 0.5, 0, 0, 0}):norm() < 1e-15, "pose at 0: %s", tostring(p0))
  check((p1 - vec{0.3, 0.2, 0.4, 0, 0, 1.2}):norm() < 1e-14, "pose at the end: %s", tostring(p1))
end

-- Position only on the Panda: the orientation rows are free, so an unreachable orientation target
-- does not stop the tip reaching its position.
do
  local panda = osclab.panda_arm()
  local q0 = panda:pose("ready")
  local x0 = panda:model(q0).x
  local target = vec{x0[1] + 0.05, x0[2] - 0.05, x0[3] + 0.05, 3.0, 0, 0}
  local res = osclab.simulate{ plant = panda, q0 = q0, duration = 2,
    controller = osclab.cartesian_computed_torque{ kp = 100, kv = 20, directions = {1, 1, 1, 0, 0, 0},
                                                    posture = q0, posture_kp = 25, posture_kv = 10 },
    trajectory = osclab.set_point{ x = target } }
  check(res.status == "completed", "position only: %s", res.reason)
  local x = res.x:row(res.samples)
  local dp = vec{x[1] - target[1], x[2] - target[2], x[3] - target[3]}
  check(dp:norm() < 1e-5, "position only: tip %g m from the target", dp:norm())
end

-- The options' messages name the option and what was expected.
do
  local ok, err = pcall(osclab.cartesian_computed_torque, { kp = 1, kv = 1, orientation_error = "euler" })
  check(not ok and err:find("orientation_error", 1, true) and err:find("rotation_vector", 1, true),
        "bad orientation_error: %s", tostring(err))
  ok, err = pcall(osclab.cartesian_computed_torque, { kp = 1, kv = 1, singularity = { method = "condition_clamp", max_condition = 0.5 } })
  check(not ok and err:find("max_condition", 1, true), "bad max_condition: %s", tostring(err))
  ok, err = pcall(osclab.pose_trajectory, { path = osclab.set_point{ x = {1, 2} }, from = rot_z(0), to = rot_z(1), duration = 1 })
  check(not ok and err:find("3-D task-space trajectory", 1, true), "2-D path: %s", tostring(err))
  ok, err = pcall(osclab.log_map, mat{{1, 2}, {3, 4}})
  check(not ok and err:find("3x3", 1, true), "log_map of a 2x2: %s", tostring(err))
end
