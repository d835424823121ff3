-- Lab 09: operational space control of the 6-D pose of a 6-joint arm after the UR5e (Khatib 1987):
-- the orientation error on SO(3), the pose law F = Lambda F* + mu + p, and the arm's singularities.
-- Beyond the lecture notes. Handout: docs/labs/09_spatial_osc.md
--
-- References: the student's exp and log maps against the engine's (osclab.exp_map, osclab.log_map)
-- and by round trip, at sampled rotations with angles from 0 to pi, both ends included; the
-- orientation error against osclab.orientation_error; closed loop against theory (with a perfect
-- model the position error obeys e'' + Kv e' + Kp e = 0 up to the zero-order hold; the
-- rotation-vector error does so exactly about a fixed axis and to first order in its angle
-- otherwise); a tracked pose path against the engine's own law; the naive Euler-angle error and the
-- singularity methods measured, not asserted.

local arm = osclab.ur5e_arm()
-- Every run is a closed loop sampled at 1 kHz: the fixed-step Runge-Kutta-Nystrom integrator
-- (internal step 1 ms) agrees with the error-controlled default there and is faster
-- (docs/performance.md).
local INTEGRATOR = "runge_kutta_nystrom4"
local kit = osclab.labkit   -- the lab helper library (docs/authoring.md)
local model_at, copy, draw = kit.model_at, kit.merge, kit.draw
local WN = 10
local KP, KV = WN * WN, 2 * WN           -- critically damped, wn = 10 rad/s on every task row
local METHODS = { "none", "damped_least_squares", "truncation", "condition_clamp" }

local function six(a) return { a, a, a, a, a, a } end

local function gains_of(p)
  return { kp = vec(p.kp), kv = vec(p.kv) }
end

--- The pose (position, rotation vector) of the flange at q: the task's x.
local function pose_at(q)
  local m = arm:model(q)
  local r = osclab.log_map(m.R)
  return vec{ m.p[1], m.p[2], m.p[3], r[1], r[2], r[3] }, m
end

local function pose_vec(p, R)
  local r = osclab.log_map(R)
  return vec{ p[1], p[2], p[3], r[1], r[2], r[3] }
end

--- Joint angles with the flange at (p, R), by damped Newton steps q += J^T (J J^T + l^2 I)^-1 e
--- from q, marching the target there from where q puts the flange (so it stays on q's branch,
--- also from a singular q).
local function ik(q, p, R)
  q = vec(q)
  local m0 = arm:model(q)
  local p0, R0 = m0.p, m0.R
  local turn = osclab.log_map(R * R0:transpose())
  for step = 1, 20 do
    local s = step / 20
    local pt, Rt = p0 + s * (vec(p) - p0), osclab.exp_map(s * turn) * R0
    for _ = 1, 30 do
      local m = arm:model(q)
      local eo = osclab.orientation_error(Rt, m.R)
      local e = vec{ pt[1] - m.p[1], pt[2] - m.p[2], pt[3] - m.p[3], eo[1], eo[2], eo[3] }
      if e:norm() < 1e-13 then break end
      local J = m.J
      q = q + J:transpose() * (J * J:transpose() + 1e-8 * mat.identity(6)):solve(e)
    end
  end
  return q
end

--- Largest |rows [from, from + 2] of e - the closed form e(t) = (e0 + (ed0 + wn e0) t) exp(-wn t)|.
local function deviation(res, from, e0, ed0, wn)
  local t, e = res:channel("t"), res:channel("e")
  local worst = 0
  for k = 1, #t do
    local d2 = 0
    for i = 1, 3 do
      local cf = (e0[i] + (ed0[i] + wn * e0[i]) * t[k]) * math.exp(-wn * t[k])
      d2 = d2 + (e[k][from + i - 1] - cf) ^ 2
    end
    worst = math.max(worst, math.sqrt(d2))
  end
  return worst
end

local function simulate_pose(controller, p, trajectory, q0, extra)
  return osclab.simulate(copy({ integrator = INTEGRATOR, plant = arm, model = arm, controller = controller,
    trajectory = trajectory, q0 = q0, duration = p.duration }, extra))
end

local function student_run(student, p, trajectory, q0, extra)
  return simulate_pose({ torque = student.pose_controller, name = "pose_controller" }, p, trajectory, q0,
                       copy({ gains = gains_of(p) }, extra))
end

-- ---- Experiment 1: the exp and log maps, and the orientation error ----------------------------

--- Rotations exp(a u) for every angle a and axis u of the params.
local function sampled(p)
  local out = {}
  for _, a in ipairs(p.angles) do
    for _, u in ipairs(p.axes) do out[#out + 1] = vec(u):normalized() * a end
  end
  return out
end

--- |a - b| for a student's vector a and the expected b, math.huge when a has another size (a
--- "vector" result may come back as a list of numbers: vec() makes it one).
local function gap(a, b)
  if type(a) == "table" then a = vec(a) end
  if a:size() ~= b:size() then return math.huge end
  return (a - b):norm()
end

--- The same for a student's matrix (3 x 3 expected).
local function gap_mat(A, B)
  local r, c = A:size()
  if r ~= 3 or c ~= 3 then return math.huge end
  return (A - B):norm()
end

local function rotations(student, p, _)
  local w = { exp = 0, generic = 0, small = 0, roundtrip = 0, beyond_pi = 0, near_pi = 0, error = 0 }
  local case = {}
  local function note(field, value, text)
    if not (value <= w[field]) then w[field], case[field] = value, text end
  end
  for _, v in ipairs(sampled(p)) do
    local a = v:norm()
    local R = osclab.exp_map(v)
    note("exp", gap_mat(student.exp_map(v), R), string.format("w = %s (angle %.17g)", tostring(v), a))
    local l = student.log_map(R)
    if type(l) == "table" then l = vec(l) end
    local text = string.format("angle %.17g: log_map returned %s, expected %s", a, tostring(l), tostring(osclab.log_map(R)))
    local err = gap(l, osclab.log_map(R))
    if a <= 1e-3 then
      note("small", err / math.max(a, 1e-300), text)       -- relative: the answer is itself tiny
    elseif a < math.pi - 1e-3 then
      note("generic", err, text)
    else
      -- Near pi the axis is found another way; at pi itself +-u are both right, so judge the round
      -- trip exp(log R) = R and the angle's range, and the vector itself up to pi - 1e-6.
      local sized = err < math.huge
      note("roundtrip", sized and (osclab.exp_map(l) - R):norm() or math.huge, text)
      note("beyond_pi", sized and math.max(0, l:norm() - math.pi) or math.huge, text)
      if a <= math.pi - 1e-6 then note("near_pi", err, text) end
    end
  end
  -- The error between two orientations that do not commute, so R_d R^T and R^T R_d differ.
  local vs = sampled{ angles = p.error_angles, axes = p.axes }
  for i = 1, #vs - 1 do
    local Rd, R = osclab.exp_map(vs[i]), osclab.exp_map(vs[i + 1] + vec{ 0.3, -0.2, 0.1 })
    local e = student.orientation_error(Rd, R)
    local expected = osclab.orientation_error(Rd, R)
    note("error", gap(e, expected), string.format("orientation_error returned %s, expected log(R_d R^T) = %s",
                                                        tostring(e), tostring(expected)))
  end
  w.case = case
  return w
end

-- ---- Experiment 2: a position step, the orientation held --------------------------------------

local function position_step(student, p, run)
  local skipped = {}
  local q0 = arm:pose(p.q0)
  local x0 = pose_at(q0)
  local target = vec(x0)
  for i = 1, 3 do target[i] = target[i] + p.offset[i] end
  local res = student_run(student, p, osclab.set_point{ x = target }, q0)
  local wn = math.sqrt(p.kp[1])
  local e0 = vec(p.offset)
  skipped[#skipped + 1] = draw(run, function()
    res:plot{ "e", title = "Pose error x_d - x: position rows e0 (1 + wn t) exp(-wn t), rotation rows held at 0",
              file = run.name .. "_e.png" }
    res:plot{ "tau_cmd", title = "Commanded torques", file = run.name .. "_tau.png" }
    res:csv(run.name .. ".csv")
  end)
  return { plots_skipped = skipped[1], result = res,
           position = deviation(res, 1, e0, vec{ 0, 0, 0 }, wn) / e0:norm(),
           orientation = deviation(res, 4, vec{ 0, 0, 0 }, vec{ 0, 0, 0 }, wn) / e0:norm() }
end

-- ---- Experiment 3: rotation steps: about a fixed axis, and with an angular velocity across it ----

local function rotation_step(student, p, run)
  local skipped = {}
  local q0 = arm:pose(p.q0)
  local x0, m0 = pose_at(q0)
  local u = vec(p.axis):normalized()
  local across = u:cross(vec{ 0, 0, 1 }):normalized()
  local wn = math.sqrt(p.kp[4])
  local runs, out = {}, { result = nil }
  local function step(a, spin)
    local Rd = osclab.exp_map(a * u) * m0.R
    local target = pose_vec(m0.p, Rd)
    local twist = spin * a * wn * across         -- omega(0): the error's derivative is -omega to first order
    local qd0 = m0.J:solve(vec{ 0, 0, 0, twist[1], twist[2], twist[3] })
    local res = student_run(student, p, osclab.set_point{ x = target }, q0, { qd0 = qd0,
      label = string.format("%.2f rad%s", a, spin ~= 0 and ", spinning across" or ", from rest") })
    runs[#runs + 1] = res
    return res, deviation(res, 4, a * u, -spin * a * wn * across, wn) / a
  end
  local r1
  r1, out.fixed_axis = step(p.angle, 0)
  out.result = r1
  _, out.large = step(p.angle, 1)
  _, out.small = step(p.angle / 2, 1)
  out.ratio = out.large / out.small
  out.x0 = x0
  skipped[#skipped + 1] = draw(run, function()
    osclab.plot_orientation_error{ results = runs,
                 title = "Orientation error log(R_d R^T): from rest, and spinning across its axis",
                 file = run.name .. "_orientation.png" }
    r1:csv(run.name .. ".csv")
  end)
  out.plots_skipped = skipped[1]
  return out
end

--- The largest distance between two runs' poses, sample by sample: |p1 - p2| + |log(R1 R2^T)|
--- (not the rotation vectors' difference, which jumps by 2 pi where the angle passes pi).
--- Runs of different lengths (one diverged) are math.huge apart.
local function pose_path_distance(a, b)
  local xa, xb = a:channel("x"), b:channel("x")
  if xa.rows ~= xb.rows then return math.huge end
  local worst = 0
  for k = 1, xa.rows do
    local dp = math.sqrt((xa[k][1] - xb[k][1]) ^ 2 + (xa[k][2] - xb[k][2]) ^ 2 + (xa[k][3] - xb[k][3]) ^ 2)
    local Ra = osclab.exp_map{ xa[k][4], xa[k][5], xa[k][6] }
    local Rb = osclab.exp_map{ xb[k][4], xb[k][5], xb[k][6] }
    worst = math.max(worst, dp + osclab.log_map(Ra * Rb:transpose()):norm())
  end
  return worst
end

-- ---- Experiment 4: a pose path, against the engine's own law ---------------------------------

local function tracking(student, p, run)
  local skipped = {}
  local q0 = arm:pose(p.q0)
  local _, m0 = pose_at(q0)
  local to = m0.p + vec(p.move)
  local traj = osclab.pose_trajectory{ path = osclab.straight_line{ from = m0.p, to = to, duration = p.move_time },
    from = m0.R, to = osclab.exp_map(vec(p.turn)) * m0.R, duration = p.move_time }
  local res = student_run(student, p, traj, q0, { label = "your pose_controller" })
  local builtin = simulate_pose(osclab.cartesian_computed_torque{ kp = vec(p.kp), kv = vec(p.kv) }, p, traj, q0,
                                { label = "osclab.cartesian_computed_torque" })
  local gap = pose_path_distance(res, builtin)
  skipped[#skipped + 1] = draw(run, function()
    res:plot{ "e", title = "Tracking a line with a slerp: pose error", file = run.name .. "_e.png" }
    res:plot{ "x", "x_d", title = "Pose (position, rotation vector) and its target", file = run.name .. "_x.png" }
    res:plot_3d{ snapshots = 6, title = "The UR5e along the line with a slerp (target frames as triads)",
                 file = run.name .. "_3d.png" }
    res:plot_orientation_error{ title = "Tracking a line with a slerp: orientation error", file = run.name .. "_orientation.png" }
    res:csv(run.name .. ".csv")
  end)
  return { plots_skipped = skipped[1], result = res, max_error = res.max_error, builtin_gap = gap,
           builtin_max_error = builtin.max_error }
end

-- ---- Experiment 5: the naive Euler-angle error, measured -------------------------------------

--- The angle the flange turned through over a run: the integral of |omega| (rows 4-6 of xdot).
local function angle_travelled(res)
  local t, xd = res:channel("t"), res:channel("xd")
  local total = 0
  for k = 2, #t do
    local w = math.sqrt(xd[k][4] ^ 2 + xd[k][5] ^ 2 + xd[k][6] ^ 2)
    total = total + w * (t[k] - t[k - 1])
  end
  return total
end

local function final_angle(res, Rd)
  return osclab.log_map(Rd * arm:model(res.final_q).R:transpose()):norm()
end

--- Two targets where the ZYX Euler difference is not the rotation to the target: pitch near pi/2
--- (gimbal lock), and yaw across +-pi (wrap-around). Your law against the engine's with
--- orientation_error = "euler_zyx", from the same start.
local function euler(student, p, run)
  local skipped = {}
  local out = {}
  local plots = {}
  for _, case in ipairs{ "gimbal", "wrap" } do
    local q0 = vec(arm:pose(p.q0))
    if case == "wrap" then
      -- Turn the base so the flange's yaw sits p.wrap_margin below +pi; the target is p.wrap_turn
      -- further about the vertical, across +pi.
      local rpy = osclab.euler_zyx(arm:model(q0).R)
      q0[1] = q0[1] + (math.pi - p.wrap_margin) - rpy[3]
    end
    local m0 = arm:model(q0)
    local Rd
    if case == "gimbal" then
      local rpy = osclab.euler_zyx(m0.R)
      Rd = osclab.exp_map{ 0, 0, rpy[3] } * osclab.exp_map{ 0, p.pitch, 0 } * osclab.exp_map{ rpy[1], 0, 0 }
    else
      Rd = osclab.exp_map{ 0, 0, p.wrap_turn } * m0.R
    end
    local target = pose_vec(m0.p, Rd)
    local e0 = osclab.orientation_error(Rd, m0.R)
    local mine = student_run(student, p, osclab.set_point{ x = target }, q0, { label = "your rotation vector" })
    local naive = simulate_pose(osclab.cartesian_computed_torque{ kp = vec(p.kp), kv = vec(p.kv), orientation_error = "euler_zyx" },
                                p, osclab.set_point{ x = target }, q0, { label = "ZYX Euler difference" })
    local wn = math.sqrt(p.kp[4])
    out[case] = {
      geodesic = e0:norm(),
      deviation = deviation(mine, 4, e0, vec{ 0, 0, 0 }, wn) / e0:norm(),
      final = final_angle(mine, Rd), travelled = angle_travelled(mine), status = mine.status,
      euler_deviation = naive.status == "completed" and deviation(naive, 4, e0, vec{ 0, 0, 0 }, wn) / e0:norm() or math.huge,
      euler_final = naive.status == "completed" and final_angle(naive, Rd) or math.huge,
      euler_travelled = angle_travelled(naive), euler_status = naive.status, euler_peak_torque = naive.peak_torque,
    }
    plots[case] = { mine, naive }
    if case == "gimbal" then out.result = mine end
  end
  skipped[#skipped + 1] = draw(run, function()
    osclab.plot_orientation_error{ results = plots.gimbal,
                 title = "Towards pitch pi/2 - 0.05: the orientation error of each law", file = run.name .. "_gimbal_orientation.png" }
    osclab.plot_orientation_error{ results = plots.wrap,
                 title = "Yaw across +-pi: the orientation error of each law", file = run.name .. "_wrap_orientation.png" }
    osclab.plot_3d{ results = plots.wrap, snapshots = 4, title = "Yaw across +-pi: each law's flange path and frames",
                    file = run.name .. "_wrap_3d.png" }
    plots.wrap[2]:csv(run.name .. "_wrap_euler.csv")
  end)
  out.plots_skipped = skipped[1]
  return out
end

-- ---- Experiment 6: the singularities, the plain inverse against three conditioning methods ----

--- Each method's parameter is set from the start of its path, so it acts only near the
--- singularity: DLS below half the manipulability there, truncation below a tenth of the smallest
--- eigenvalue of J M^-1 J^T there, the clamp at ten times its condition number there.
local function handling(method, start)
  if method == "none" then return { method = "none" } end
  local A = start.J * start.M:solve(start.J:transpose())
  local _, e = A:svd()                            -- A is symmetric positive definite: its eigenvalues
  if method == "damped_least_squares" then
    return { method = method, threshold = start.manipulability / 2, max_damping = 0.05 }
  elseif method == "truncation" then
    return { method = method, eigenvalue_floor = e[6] / 10 }
  end
  return { method = method, max_condition = 10 * e[1] / e[6] }
end

--- One path per singularity type: `through` a line at the singular pose's orientation across it
--- (started by IK on the side of the nudge), or `onto` the singular pose from the nudged one (a line
--- with a slerp) and held there. Returns a row of the comparison per method. (Your law is the plain
--- inverse: on the wrist line it gives the "none" row to round-off.)
local function singular_path(p, kind, run)
  local s = p.paths[kind]
  local qs = type(s.pose) == "string" and arm:pose(s.pose) or vec(s.pose)
  local ms = arm:model(qs)
  local q0, traj
  if s.through then
    local dir = vec(s.through):normalized()
    local from, to = ms.p - s.distance * dir, ms.p + s.distance * dir
    q0 = ik(qs + vec(s.nudge), from, ms.R)
    traj = osclab.pose_trajectory{ path = osclab.straight_line{ from = from, to = to, duration = s.move_time },
                                   from = ms.R, to = ms.R, duration = s.move_time }
  else
    q0 = qs + vec(s.nudge)
    local m0 = arm:model(q0)
    traj = osclab.pose_trajectory{ path = osclab.straight_line{ from = m0.p, to = ms.p, duration = s.move_time },
                                   from = m0.R, to = ms.R, duration = s.move_time }
  end
  local start = arm:model(q0)
  local rows, runs = {}, {}
  local function row(res, label)
    local qd, peak = res:channel("qd"), 0
    for k = 1, qd.rows do for i = 1, 6 do peak = math.max(peak, math.abs(qd[k][i])) end end
    local n, first, last = 0, nil, nil
    for _, ev in ipairs(res.events) do
      if ev.kind == "singularity" then n, first, last = n + 1, first or ev.t, ev.t end
    end
    rows[#rows + 1] = { label = label, status = res.status, peak_torque = res.peak_torque, peak_speed = peak,
                        max_error = res.max_error, final_error = res.final_error, events = n, first = first, last = last }
    runs[#runs + 1] = res
  end
  for _, method in ipairs(METHODS) do
    local res = simulate_pose(osclab.cartesian_computed_torque{ kp = vec(p.kp), kv = vec(p.kv),
                                singularity = handling(method, start) }, p, traj, q0, { label = method, duration = s.duration })
    row(res, method)
  end
  local skipped = draw(run, function()
    osclab.plot{ results = runs, channel = "qd", title = kind .. " singularity: joint speeds of each method",
                 file = run.name .. "_" .. kind .. "_qd.png" }
    if kind == "wrist" then
      osclab.plot{ results = runs, channel = "e", components = { 1, 2, 3 },
                   title = "Wrist singularity: position error of each method", file = run.name .. "_wrist_e.png" }
      osclab.plot{ results = { runs[1] }, channel = "condition", log_y = true,
                   title = "Wrist singularity: condition number of J along the line", file = run.name .. "_wrist_condition.png" }
      osclab.plot_3d{ results = { runs[1], runs[4] }, snapshots = 5, desired_frames = false,
                      title = "The line through the wrist singularity: plain inverse and condition clamp",
                      file = run.name .. "_wrist_3d.png" }
    end
  end)
  return rows, runs[1], skipped
end

--- The engine's law only: no student code, so the table is there whatever the solution does.
local function singularities(_, p, run)
  local out = { types = {} }
  for _, kind in ipairs{ "wrist", "elbow", "shoulder" } do
    local rows, res, skipped = singular_path(p, kind, run)
    out.plots_skipped = out.plots_skipped or skipped
    out.types[#out.types + 1] = { kind = kind, rows = rows }
    if kind == "wrist" then out.result = res end
  end
  return out
end

-- ---- Parameters ------------------------------------------------------------------------------

local GAINS = { kp = six(KP), kv = six(KV) }
-- Two of them with a negative largest component: near pi the axis comes from a column of u u^T,
-- which has that component's sign, so its sign must be set from vee(R - R^T).
local AXES = { { 1, 0, 0 }, { 0, 0, 1 }, { 1, 2, -1 }, { -0.3, 0.1, 0.9 }, { 0.2, -1, 0.3 } }
local PI = math.pi
local ROTATIONS = {
  angles = { 0, 1e-12, 1e-9, 1e-6, 1e-3, 0.5, 1.0, 2.0, 3.0, PI - 1e-3, PI - 1e-6, PI - 1e-9, PI - 1e-12, PI },
  axes = AXES, error_angles = { 0.4, 1.3, 2.9 },
}
local HIDDEN_ROTATIONS = {
  angles = { 1e-10, 1e-4, 0.05, 1.7, 2.6, PI - 1e-5, PI - 1e-10, PI },
  axes = { { 0.6, -0.8, 0 }, { -1, -1, 1 }, { 0.2, 0.9, -0.4 } }, error_angles = { 0.7, 2.2, 3.1 },
}
local POSITION = copy(GAINS, { q0 = "ready", offset = { 0.06, -0.04, 0.05 }, duration = 0.8 })
local ROTATION = copy(GAINS, { q0 = "ready", axis = { 1, 2, -1 }, angle = 0.4, duration = 0.8 })
local TRACKING = copy(GAINS, { q0 = "ready", move = { 0.1, 0.15, -0.1 }, turn = { 0.3, -0.4, 0.5 },
                               move_time = 1.0, duration = 1.2 })
local EULER = copy(GAINS, { q0 = "ready", pitch = PI / 2 - 0.05, wrap_margin = 0.15, wrap_turn = 0.3, duration = 1.0 })
local SINGULAR = copy(GAINS, { paths = {
  -- A line across the wrist singularity (q5 = 0: axes 4 and 6 parallel) at the tool's orientation there.
  wrist = { pose = "wrist_singular", nudge = { 0, 0, 0, 0, 0.2, 0 }, through = { 0, 1, 0 }, distance = 0.1,
            move_time = 1.0, duration = 1.3 },
  -- Onto the stretched arm (q3 = 0) from the elbow bent by 0.5 rad, and held there.
  elbow = { pose = "elbow_singular", nudge = { 0, 0.25, -0.5, 0.25, 0, 0 },
            move_time = 1.0, duration = 1.3 },
  -- Onto the wrist centre on the base axis from 0.15 rad of shoulder lift away, and held there.
  shoulder = { pose = "shoulder_singular", nudge = { 0, 0.15, 0, 0, 0, 0 }, move_time = 1.0, duration = 1.3 },
} })

-- ---- Checks ----------------------------------------------------------------------------------

local function completed_and(field, what)
  return function(out, _, c)
    local ok, detail = osclab.expect.completed(out.result)
    if not ok then return false, detail end
    return osclab.expect.at_most(out[field], c.tolerance, what)
  end
end

local function rotation_field(field, what)
  return function(out, _, c)
    local case = type(out.case) == "table" and out.case[field]
    return osclab.expect.at_most(out[field], c.tolerance, what .. (case and (" (" .. case .. ")") or ""))
  end
end

-- Tolerances. The maps are closed forms: round-off only (1e-12 here, 1e-9 relative near 0, where a
-- first-order shortcut vee(R - R^T) / 2 is off by theta^2 / 6 and a zero returned by theta = 0 is
-- off by 1). Closed loop with a perfect model at 1 kHz: the position error leaves its closed form by
-- 2e-3 of the step in the reference (the zero-order hold); about a fixed axis the rotation vector
-- does by as little; spinning across the axis the rotation vector deviates by 0.08 of its angle at
-- 0.4 rad (first order in the angle: 0.04 at 0.2 rad).
local MAP, SMALL = 1e-12, 1e-9
local CLOSED_FORM = 1e-2
-- After 1 s at wn = 10 the closed form leaves 11 exp(-10) = 5e-4 of the step.
local FINAL = 2e-3

return osclab.lab{
  id       = "09_spatial_osc",
  title    = "Lab 09: spatial operational space control (UR5e pose task, SO(3) errors, singularities)",
  handout  = "../docs/labs/09_spatial_osc.md",
  starter  = "../starters/09_spatial_osc.lua",
  solution = "../solutions/09_spatial_osc.lua",

  functions = {
    { name = "exp_map", result = "matrix", receives = "w: rotation vector (3)", returns = "R = exp([w]x) (3x3)" },
    { name = "log_map", result = "vector", receives = "R: rotation matrix (3x3)", returns = "theta u, theta in [0, pi] (3)" },
    { name = "orientation_error", result = "vector", receives = "R_d, R (3x3)", returns = "log(R_d R^T) (3)" },
    { name = "pose_controller", result = "vector",
      receives = "ctx: x, xdot, x_d, xd_d, xdd_d, R, M, Cqd, g, J, Jdqd, Lambda, gains.kp, gains.kv",
      returns = "tau: joint torques (6)" },
  },

  experiments = {
    { name = "rotations", controller = "-", task = "exp, log, error at sampled rotations",
      uses = { "exp_map", "log_map", "orientation_error" }, params = ROTATIONS, run = rotations },
    { name = "position_step", controller = "your pose law", task = "position step, orientation held",
      uses = { "exp_map", "log_map", "orientation_error", "pose_controller" }, params = POSITION, run = position_step },
    { name = "rotation_step", controller = "your pose law", task = "rotation steps of 0.4 and 0.2 rad",
      uses = { "exp_map", "log_map", "orientation_error", "pose_controller" }, params = ROTATION, run = rotation_step },
    { name = "tracking", controller = "your pose law", task = "line + slerp, 1 s",
      uses = { "exp_map", "log_map", "orientation_error", "pose_controller" }, params = TRACKING, run = tracking },
    { name = "euler", controller = "your pose law", task = "near gimbal lock; yaw across pi",
      uses = { "exp_map", "log_map", "orientation_error", "pose_controller" }, params = EULER, run = euler },
    { name = "singularities", controller = "built-in, 4 methods", task = "wrist, elbow, shoulder paths",
      uses = {}, params = SINGULAR, run = singularities },
  },

  checks = {
    { name = "exp_map is Rodrigues' formula", experiment = "rotations", points = 1, tolerance = MAP,
      message = "exp_map(w) should equal osclab.exp_map(w), also for w = 0 and tiny w",
      check = rotation_field("exp", "largest |exp_map(w) - osclab.exp_map(w)|") },
    { name = "log_map inverts exp_map", experiment = "rotations", points = 2, tolerance = MAP,
      message = "log_map(R) should equal osclab.log_map(R) for angles 0.5 to 3 rad",
      check = rotation_field("generic", "largest |log_map(R) - osclab.log_map(R)|") },
    { name = "log_map near angle 0", experiment = "rotations", points = 1, tolerance = SMALL,
      message = "for angles 0 to 1e-3 rad log_map should be right relative to the angle (theta / sin theta -> 1)",
      check = rotation_field("small", "largest |log_map(R) - theta u| / theta") },
    { name = "log_map near angle pi", experiment = "rotations", points = 2, tolerance = MAP,
      message = "for angles pi - 1e-3 to pi, exp(log_map(R)) should give R back with the angle in [0, pi]",
      check = function(out, _, c)
        local case = type(out.case) == "table" and out.case or {}
        return osclab.expect.all(
          { osclab.expect.at_most(out.roundtrip, 1e-9, "largest |exp(log_map(R)) - R|" .. (case.roundtrip and (" (" .. case.roundtrip .. ")") or "")) },
          { osclab.expect.at_most(out.beyond_pi, c.tolerance, "largest |log_map(R)| - pi" .. (case.beyond_pi and (" (" .. case.beyond_pi .. ")") or "")) },
          { osclab.expect.at_most(out.near_pi, 1e-9, "largest |log_map(R) - osclab.log_map(R)| up to pi - 1e-6" .. (case.near_pi and (" (" .. case.near_pi .. ")") or "")) })
      end },
    { name = "orientation_error is log(R_d R^T)", experiment = "rotations", points = 2, tolerance = MAP,
      message = "orientation_error(R_d, R) should be the rotation vector of R_d R^T (not of R^T R_d, not an angle difference)",
      check = rotation_field("error", "largest |orientation_error - osclab.orientation_error|") },
    { name = "the maps at other rotations (hidden)", experiment = "rotations", points = 1, visibility = "hidden",
      tolerance = MAP, params = HIDDEN_ROTATIONS,
      message = "exp_map, log_map and orientation_error should hold at other axes and angles, near 0 and pi too",
      check = function(out, _, c)
        local ok = out.exp <= c.tolerance and out.generic <= c.tolerance and out.small <= SMALL and out.roundtrip <= 1e-9
                   and out.beyond_pi <= c.tolerance and out.near_pi <= 1e-9 and out.error <= c.tolerance
        return ok, string.format("exp %.1e, log %.1e, near 0 %.1e (relative), round trip near pi %.1e, error %.1e",
                                 out.exp, out.generic, out.small, out.roundtrip, out.error)
      end },
    { name = "position step: the closed form", experiment = "position_step", points = 2, tolerance = CLOSED_FORM,
      message = "with a perfect model the position error should follow e0 (1 + wn t) exp(-wn t) and the orientation stay put",
      check = function(out, _, c)
        local ok, detail = osclab.expect.completed(out.result)
        if not ok then return false, detail end
        return osclab.expect.all(
          { osclab.expect.at_most(out.position, c.tolerance, "largest |e_p - closed form| / |e0|") },
          { osclab.expect.at_most(out.orientation, c.tolerance, "largest |e_o| / |e0| [rad/m]") })
      end },
    { name = "position step elsewhere with other gains (hidden)", experiment = "position_step", points = 1,
      visibility = "hidden", tolerance = CLOSED_FORM,
      params = { offset = { -0.05, 0.07, -0.03 }, kp = { 225, 225, 225, 64, 64, 64 }, kv = { 30, 30, 30, 16, 16, 16 } },
      message = "the closed form with Kp = 225 on the position rows (and 64 on the orientation rows)",
      check = function(out, _, c)
        local ok, detail = osclab.expect.completed(out.result)
        if not ok then return false, detail end
        return osclab.expect.all(
          { osclab.expect.at_most(out.position, c.tolerance, "largest |e_p - closed form| / |e0|") },
          { osclab.expect.at_most(out.orientation, c.tolerance, "largest |e_o| / |e0| [rad/m]") })
      end },
    { name = "rotation about a fixed axis: the closed form", experiment = "rotation_step", points = 2, tolerance = CLOSED_FORM,
      message = "from rest the flange turns about the error's own axis and log(R_d R^T) follows e0 (1 + wn t) exp(-wn t)",
      check = completed_and("fixed_axis", "largest |e_o - closed form| / angle") },
    { name = "spinning across the axis: first order in the angle", experiment = "rotation_step", points = 1, tolerance = 0.12,
      message = "with an angular velocity across the error's axis, the rotation vector leaves the closed form by O(angle^2): "
                .. "at most 0.12 of the angle at 0.4 rad, halved at 0.2 rad",
      check = function(out, _, c)
        local ok, detail = osclab.expect.completed(out.result)
        if not ok then return false, detail end
        return osclab.expect.all(
          { osclab.expect.at_most(out.large, c.tolerance, "largest |e_o - closed form| / angle at 0.4 rad") },
          { osclab.expect.at_least(out.ratio, 1.6, "its ratio at 0.4 rad to that at 0.2 rad") })
      end },
    { name = "rotation steps with other gains (hidden)", experiment = "rotation_step", points = 1, visibility = "hidden",
      tolerance = CLOSED_FORM, params = { axis = { -2, 0.5, 1 }, angle = 0.5,
                                          kp = { 100, 100, 100, 225, 225, 225 }, kv = { 20, 20, 20, 30, 30, 30 } },
      message = "about another axis with Kp = 225 on the orientation rows",
      check = completed_and("fixed_axis", "largest |e_o - closed form| / angle") },
    { name = "a pose path is tracked", experiment = "tracking", points = 2, tolerance = 1e-3,
      message = "along a line with a slerp the pose error should stay below 1e-3 (m and rad)",
      check = completed_and("max_error", "largest |x_d - x|") },
    { name = "the same law as the engine's", experiment = "tracking", points = 1, tolerance = 1e-7,
      message = "your run should match osclab.cartesian_computed_torque's (F = Lambda F* + mu + p) on the same path",
      check = completed_and("builtin_gap", "largest difference of the pose paths") },
    { name = "another path with other gains (hidden)", experiment = "tracking", points = 1, visibility = "hidden",
      tolerance = 1e-7, params = { move = { -0.12, 0.05, 0.12 }, turn = { -0.6, 0.2, -0.3 },
                                   kp = { 150, 150, 150, 100, 100, 100 }, kv = { 24.5, 24.5, 24.5, 20, 20, 20 } },
      message = "another line and turn with Kp = 150 / 100: your run should match the engine's law",
      check = completed_and("builtin_gap", "largest difference of the pose paths") },
    { name = "near gimbal lock the rotation vector works", experiment = "euler", points = 1, tolerance = CLOSED_FORM,
      message = "towards pitch pi/2 - 0.05 your law's error should follow the closed form and reach the target",
      check = function(out, _, c)
        local g = type(out.gimbal) == "table" and out.gimbal or {}
        return osclab.expect.all(
          { osclab.expect.at_most(g.deviation, c.tolerance, "largest |e_o - closed form| / |e0|") },
          { osclab.expect.at_most(g.final and g.final / g.geodesic, FINAL, "angle to the target at the end / at the start") })
      end },
    { name = "across yaw = pi it turns the short way", experiment = "euler", points = 1, tolerance = 1.05,
      message = "a 0.3 rad turn across yaw = pi: your flange should turn about 0.3 rad, not the 6 rad of the long way",
      check = function(out, _, c)
        local w = type(out.wrap) == "table" and out.wrap or {}
        return osclab.expect.all(
          { osclab.expect.at_most(w.travelled and w.travelled / w.geodesic, c.tolerance, "angle turned / the 0.3 rad") },
          { osclab.expect.at_most(w.final and w.final / w.geodesic, FINAL, "angle to the target at the end / at the start") })
      end },
  },

  -- Mutants of the reference's log map that compute the same (docs/authoring.md, "How strong are
  -- the checks?"); lines are solutions/09_spatial_osc.lua's.
  equivalent_mutants = {
    { rule = "transpose", line = 25, reason = "trace(R^T) = trace(R)" },
    { rule = "compare", line = 27, reason = "cos(theta) is never exactly -0.9 at a sampled rotation, and both branches are exact to rounding there" },
    { rule = "sign", line = 27, reason = "the branch through the symmetric part is exact to rounding for every angle from 0.45 rad (cos = 0.9) to pi; the switch only has to come before the general formula loses digits, within about 1e-4 rad of pi" },
    { rule = "constant", line = 27, mutant = "-0.99", reason = "at cos(theta) = -0.99 (theta = 3.0) sin(theta) = 0.14: the general formula is still exact to rounding" },
    { rule = "compare", line = 28, reason = "|vee(R - R^T)| / 2 is never exactly 1e-8 at a sampled rotation; at 1e-8 both forms agree to rounding" },
    { rule = "constant", line = 28, mutant = "1.1e-08", reason = "theta / sin(theta) = 1 to rounding below 1e-7 rad as well: both switch points give the same vector" },
    { rule = "inverse", line = 31, reason = "R is a rotation: R^-1 = R^T to rounding" },
    { rule = "constant", line = 33, mutant = "3.3", reason = "a for loop from 2 to 3.3 runs j = 2, 3, as to 3" },
    { rule = "compare", line = 33, reason = "on a tie of the largest diagonal entries either column is a nonzero multiple of u (the sign is set next)" },
    { rule = "compare", line = 36, reason = "u . vee(R - R^T) = 0 only at theta = pi exactly, where u and -u are the same rotation" },
    { rule = "inverse", line = 42, reason = "R is a rotation: R^-1 = R^T to rounding" },
  },

  summary = function(o)
    local lines = {}
    local ps = o.position_step
    if ps and ps.position then
      lines[#lines + 1] = string.format("Position step: the error off e0 (1 + wn t) exp(-wn t) by %.2e of the step; "
        .. "the held orientation moved %.2e rad per m of step", ps.position, ps.orientation)
    end
    local rs = o.rotation_step
    if rs and rs.fixed_axis then
      lines[#lines + 1] = string.format("Rotation steps, |e_o - closed form| / angle: %.2e about a fixed axis; "
        .. "spinning across it %.3f at 0.4 rad, %.3f at 0.2 rad (ratio %.2f; first order in the angle gives 2)",
        rs.fixed_axis, rs.large, rs.small, rs.ratio)
    end
    local tr = o.tracking
    if tr and tr.builtin_gap then
      lines[#lines + 1] = string.format("Line + slerp: largest pose error %.2e; your run against the engine's law: %.1e apart",
                                        tr.result.max_error, tr.builtin_gap)
    end
    local eu = o.euler
    if eu and eu.gimbal and eu.wrap then
      lines[#lines + 1] = "Orientation error: rotation vector (yours) against the ZYX Euler difference (the engine's euler_zyx)"
      lines[#lines + 1] = "  target                      off the closed form / |e0|   angle left at the end   angle turned"
      for _, k in ipairs{ "gimbal", "wrap" } do
        local c = eu[k]
        local name = k == "gimbal" and "pitch pi/2 - 0.05" or "yaw 0.3 across pi"
        lines[#lines + 1] = string.format("  %-18s yours    %10.2e                %10.2e rad       %6.3f rad (shortest %.3f)",
                                          name, c.deviation, c.final, c.travelled, c.geodesic)
        lines[#lines + 1] = string.format("  %-18s Euler    %10.2e                %10.2e rad       %6.3f rad%s", "",
                                          c.euler_deviation, c.euler_final, c.euler_travelled,
                                          c.euler_status ~= "completed" and (" (" .. c.euler_status .. ")") or "")
      end
    end
    local sg = o.singularities
    if sg and sg.types then
      lines[#lines + 1] = "Singularities (the engine's law; each method's parameter set from the path's start):"
      lines[#lines + 1] = "  path      method                    peak |tau|  peak |qd|  max |e|    final |e|  singularity events"
      for _, t in ipairs(sg.types) do
        for i, r in ipairs(t.rows) do
          local when = r.events > 0 and string.format("%d, t = %.3f .. %.3f s", r.events, r.first, r.last) or "0"
          lines[#lines + 1] = string.format("  %-9s %-25s %7.1f Nm %6.2f r/s %9.2e %9.2e  %s%s", i == 1 and t.kind or "",
            r.label, r.peak_torque, r.peak_speed, r.max_error, r.final_error, when,
            r.status ~= "completed" and (" (" .. r.status .. ")") or "")
        end
      end
    end
    return kit.plot_notes(o, lines)   -- and a note for each experiment whose plots were skipped
  end,
}
