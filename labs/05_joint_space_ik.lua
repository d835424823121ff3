-- Lab 05: the joint-based architecture (lecture notes, section 3).
-- Handout: docs/labs/05_joint_space_ik.md
--
-- The student writes the translator in front of joint computed torque: inverse kinematics (both
-- elbow branches), qd_d = J^-1 xd_d and the analytic qdd_d = J^-1 (xdd_d - Jdot qd_d). The lab
-- closes the loop with joint computed torque, and replaces the analytic qdd_d by numerical
-- differencing to measure what differencing costs (lag, and noise amplification).
-- References: the lab's own closed forms of theory.md (forward kinematics, J, Jdot qd), written
-- independently of the student's; the differencing lag is held to its Taylor value (T/2, T).

local L1, L2 = 1.0, 1.0
local ARM = { l1 = L1, l2 = L2 }
local arm = osclab.two_link_arm{ l1 = L1, l2 = L2 }
-- Every run is a closed loop sampled at 100 Hz or 1 kHz: the fixed-step Runge-Kutta-Nystrom integrator
-- (internal step 1 ms) agrees with the error-controlled default to 1e-8 there and is faster
-- (docs/performance.md).
local INTEGRATOR = "runge_kutta_nystrom4"
local kit = osclab.labkit   -- the lab helper library (docs/authoring.md)
local draw = kit.draw
local function ik(x, elbow_up) return kit.two_link_ik(x, L1, L2, elbow_up and "up" or "down") end
local KP, KV = 100, 20                 -- joint computed torque (theory.md's typical values)

-- ---- Lab-side closed forms (the reference the differencing statistics are measured against) ---

local function fk(q)
  return vec{ L1 * math.cos(q[1]) + L2 * math.cos(q[1] + q[2]), L1 * math.sin(q[1]) + L2 * math.sin(q[1] + q[2]) }
end

local function jacobian(q)
  local s1, c1, s12, c12 = math.sin(q[1]), math.cos(q[1]), math.sin(q[1] + q[2]), math.cos(q[1] + q[2])
  return mat{ { -L1 * s1 - L2 * s12, -L2 * s12 }, { L1 * c1 + L2 * c12, L2 * c12 } }
end

local function jdot_qd(q, qd)
  local w1, w12 = qd[1], qd[1] + qd[2]
  return vec{ -(L1 * math.cos(q[1]) * w1 ^ 2 + L2 * math.cos(q[1] + q[2]) * w12 ^ 2),
              -(L1 * math.sin(q[1]) * w1 ^ 2 + L2 * math.sin(q[1] + q[2]) * w12 ^ 2) }
end

--- Analytic q_d, qd_d, qdd_d of a tip motion.
local function exact_joint_motion(x, xd, xdd, elbow_up)
  local q = ik(x, elbow_up)
  local J = jacobian(q)
  local qd = J:solve(xd)
  return q, qd, J:solve(xdd - jdot_qd(q, qd))
end

--- A reproducible Gaussian sequence (64-bit LCG + Box-Muller): the noise of a measured reference.
local function gaussian_source(seed)
  local s = seed
  local function uniform()
    s = s * 6364136223846793005 + 1442695040888963407   -- wraps modulo 2^64 (Lua 5.4 integers)
    return ((s >> 11) + 0.5) / 9007199254740992.0
  end
  return function()
    return math.sqrt(-2 * math.log(uniform())) * math.cos(2 * math.pi * uniform())
  end
end

-- ---- Experiments -----------------------------------------------------------------------------

--- Experiment 1: the student's IK through forward kinematics, both branches.
--- The arm is { l1 = p.l1, l2 = p.l2 }; p.edge (or false) lists targets on the workspace's
--- boundary, off by round-off, where only the round trip is judged (the branch is undefined there).
local function ik_round_trip(student, p, _)
  local worst, worst_case, wrong_branch, first_wrong = 0, "", 0, ""
  local lengths = { l1 = p.l1, l2 = p.l2 }
  local function reach_of(q)
    return vec{ p.l1 * math.cos(q[1]) + p.l2 * math.cos(q[1] + q[2]), p.l1 * math.sin(q[1]) + p.l2 * math.sin(q[1] + q[2]) }
  end
  for _, x in ipairs(p.edge or {}) do
    for _, up in ipairs{ true, false } do
      local q = student.inverse_kinematics(vec(x), lengths, up)
      local reached = reach_of(q)
      local d = math.sqrt((reached[1] - x[1]) ^ 2 + (reached[2] - x[2]) ^ 2)
      if not (d <= worst) then
        worst = d
        worst_case = string.format("target (%.15g, %.15g) on the workspace's edge, elbow_up = %s: q = (%.6f, %.6f)",
                                   x[1], x[2], tostring(up), q[1], q[2])
      end
    end
  end
  for _, x in ipairs(p.targets) do
    for _, up in ipairs{ true, false } do
      local q = student.inverse_kinematics(vec(x), lengths, up)
      local reached = reach_of(q)
      local d = math.sqrt((reached[1] - x[1]) ^ 2 + (reached[2] - x[2]) ^ 2)
      if not (d <= worst) then
        worst = d
        worst_case = string.format("target (%g, %g), elbow_up = %s: q = (%.6f, %.6f) reaches (%.6f, %.6f)",
                                   x[1], x[2], tostring(up), q[1], q[2], reached[1], reached[2])
      end
      if (up and not (q[2] < 0)) or (not up and not (q[2] > 0)) then
        wrong_branch = wrong_branch + 1
        if first_wrong == "" then
          first_wrong = string.format("target (%g, %g), elbow_up = %s gave q2 = %.4f (expected %s)",
                                      x[1], x[2], tostring(up), q[2], up and "q2 < 0" or "q2 > 0")
        end
      end
    end
  end
  return { round_trip = worst, worst = worst_case, wrong_branch = wrong_branch, first_wrong = first_wrong,
           cases = 2 * #p.targets + 2 * #(p.edge or {}) }
end

--- Experiment 2: the rates through the identities J qd = xd and J qdd + Jdot qd = xdd.
local function rate_identities(student, p, _)
  local worst_v, worst_a, case_v, case_a = 0, 0, "", ""
  for i, s in ipairs(p.states) do
    local q, qd, xd, xdd = vec(s.q), vec(s.qd), vec(s.xd), vec(s.xdd)
    local v = student.joint_velocity(q, xd, ARM)
    local J = jacobian(q)
    local dv = (J * v - xd):norm() / xd:norm()
    if not (dv <= worst_v) then worst_v, case_v = dv, string.format("state %d: J qd_d - xd_d = %s", i, tostring(J * v - xd)) end
    local a = student.joint_acceleration(q, qd, xdd, ARM)
    local r = J * a + jdot_qd(q, qd) - xdd
    local da = r:norm() / xdd:norm()
    if not (da <= worst_a) then worst_a, case_a = da, string.format("state %d: J qdd_d + Jdot qd_d - xdd_d = %s", i, tostring(r)) end
  end
  return { velocity = worst_v, velocity_case = case_v, acceleration = worst_a, acceleration_case = case_a }
end

--- Experiments 3-9: the circle through the student's translator and joint computed torque.
--- p.mode: "analytic" (the student's qdd_d), "one_difference" (backward difference of the
--- student's qd_d), "positions" (qd_d and qdd_d both differenced from the student's q_d).
local function circle(student, p, run)
  local skipped = {}                   -- why plots could not be drawn, if they could not
  local T = 1 / p.rate
  local traj = osclab.circle{ centre = vec(p.centre), radius = p.radius, period = p.period }
  local x0, xd0, xdd0 = traj:at(0)
  local q0, qd0 = exact_joint_motion(x0, xd0, xdd0, p.elbow_up)
  local noise = gaussian_source(p.seed or 1)

  local prev_q, prev2_q, prev_qd              -- the differencer's memory (this run only)
  local log_t, log_used, log_exact = {}, {}, {}  -- qdd_d used against the analytic one (joint 1 and 2)
  local controller = function(ctx)
    local x_d = ctx.x_d
    if p.noise > 0 then x_d = x_d + p.noise * vec{ noise(), noise() } end
    local q_d = student.inverse_kinematics(x_d, ARM, p.elbow_up)
    local qd_d, qdd_d
    if p.mode == "positions" then
      qd_d = prev_q and (q_d - prev_q) / T or vec{ 0, 0 }
      qdd_d = prev2_q and (q_d - 2 * prev_q + prev2_q) / (T * T) or vec{ 0, 0 }
      prev2_q, prev_q = prev_q, q_d
    else
      qd_d = student.joint_velocity(q_d, ctx.xd_d, ARM)
      if p.mode == "one_difference" then
        qdd_d = prev_qd and (qd_d - prev_qd) / T or vec{ 0, 0 }
        prev_qd = qd_d
      else
        qdd_d = student.joint_acceleration(q_d, qd_d, ctx.xdd_d, ARM)
      end
    end
    local _, _, exact = exact_joint_motion(ctx.x_d, ctx.xd_d, ctx.xdd_d, p.elbow_up)
    log_t[#log_t + 1], log_used[#log_used + 1], log_exact[#log_exact + 1] = ctx.t, qdd_d, exact
    return ctx.M * (qdd_d + KV * (qd_d - ctx.qd) + KP * (q_d - ctx.q)) + ctx.Cqd + ctx.g
  end
  local res = osclab.simulate{ integrator = INTEGRATOR,
    plant = arm, model = arm, controller = controller, trajectory = traj,
    q0 = q0, qd0 = qd0, duration = p.duration, rate = p.rate, label = p.label,
  }

  -- Statistics after the start-up (the differencer has no history at t = 0).
  local t, e, tau = res:channel("t"), res:channel("e"), res:channel("tau_cmd")
  local sum_e2, max_e, n, sum_dtau2, nd = 0, 0, 0, 0, 0
  for k = 1, #t do
    if t[k] >= p.settle then
      local ek = math.sqrt(e[k][1] ^ 2 + e[k][2] ^ 2)
      sum_e2, max_e, n = sum_e2 + ek * ek, math.max(max_e, ek), n + 1
      if k > 1 then
        sum_dtau2 = sum_dtau2 + (tau[k][1] - tau[k - 1][1]) ^ 2 + (tau[k][2] - tau[k - 1][2]) ^ 2
        nd = nd + 1
      end
    end
  end
  -- Lag of the qdd_d used behind the analytic one: used(t) ~ exact(t - lag) ~ exact - lag exact',
  -- so lag = <exact - used, exact'> / <exact', exact'> (exact' by central differences).
  local num, den, sum_d2, nq = 0, 0, 0, 0
  for k = 2, #log_t - 1 do
    if log_t[k] >= p.settle then
      for i = 1, 2 do
        local slope = (log_exact[k + 1][i] - log_exact[k - 1][i]) / (2 * T)
        local d = log_exact[k][i] - log_used[k][i]
        num, den, sum_d2, nq = num + d * slope, den + slope * slope, sum_d2 + d * d, nq + 1
      end
    end
  end
  skipped[#skipped + 1] = draw(run, function()
    res:csv(run.name .. ".csv")
    res:plot_xy{ title = p.label .. ": the tip on the circle", file = run.name .. "_xy.png" }
    res:plot{ "e", title = p.label .. ": tip error x_d - x [m]", file = run.name .. "_error.png" }
    res:plot{ "q", title = p.label .. ": joint angles", file = run.name .. "_q.png" }
    res:plot{ "tau_cmd", title = p.label .. ": commanded torques", file = run.name .. "_tau.png" }
  end)
  return { plots_skipped = skipped[1],
    result = res,
    rms_tip_error = math.sqrt(sum_e2 / math.max(n, 1)), max_tip_error = max_e,
    torque_chatter = math.sqrt(sum_dtau2 / math.max(nd, 1)),
    qdd_rms_error = math.sqrt(sum_d2 / math.max(nq, 1)),
    lag = den > 0 and num / den or 0 / 0, period = T,
  }
end

-- ---- Parameters ------------------------------------------------------------------------------

local CIRCLE = { centre = { 1.0, 0.6 }, radius = 0.4, period = 2.0, duration = 4.0, settle = 0.25,
                 rate = 1000, noise = 0, elbow_up = true, mode = "analytic" }
local function circle_params(extra) return kit.merge(CIRCLE, extra) end

local VISIBLE_TARGETS = { { 1.2, 0.5 }, { 0.4, 1.3 }, { 1.6, -0.2 } }
-- Hidden: another arm (l1 = 0.8, l2 = 0.5: reach 0.3 to 1.3 m), all four quadrants, a short
-- reach (elbow nearly folded) and one near full reach; and targets on the workspace's outer and
-- inner edge, off by a relative 1e-12 (round-off), where IK must clamp cos q2 to [-1, 1].
local HIDDEN_ARM = { l1 = 0.8, l2 = 0.5 }
local HIDDEN_TARGETS = { { -0.3, 0.9 }, { -1.1, -0.4 }, { 0.2, -1.2 }, { 0.25, 0.2 }, { 0.85, 0.95 } }
local EDGE_TARGETS = { { 0.78 * (1 + 1e-12), 1.04 * (1 + 1e-12) }, { -0.24 * (1 - 1e-12), 0.18 * (1 - 1e-12) } }

local VISIBLE_STATES = {
  { q = { 0.4, 1.1 }, qd = { 0.7, -1.3 }, xd = { 0.5, -0.8 }, xdd = { 0.5, -2.0 } },
  { q = { 1.0, -1.4 }, qd = { -0.5, 2.0 }, xd = { -1.2, 0.3 }, xdd = { 3.0, 1.0 } },
}
local HIDDEN_STATES = {
  { q = { -2.1, 0.6 }, qd = { 2.5, 1.5 }, xd = { 0.2, 0.9 }, xdd = { -1.5, 4.0 } },
  { q = { 2.8, -2.2 }, qd = { -1.0, -3.0 }, xd = { 1.1, 1.1 }, xdd = { 0.1, -0.7 } },
}

-- ---- Checks ----------------------------------------------------------------------------------

local function round_trip_check(out, _, c)
  return osclab.expect.at_most(out.round_trip, c.tolerance,
    "largest |f(q) - x_d| [m] over " .. out.cases .. " IK calls (" .. out.worst .. ")")
end

local function branch_check(out)
  if out.wrong_branch == 0 then return true, "every call returned the branch asked for" end
  return false, string.format("%d of %d calls returned the other branch; first: %s",
                              out.wrong_branch, out.cases, out.first_wrong)
end

local function tracking_check(out, _, c)
  local ok, detail = osclab.expect.completed(out.result)
  if not ok then return false, detail end
  return osclab.expect.at_most(out.max_tip_error, c.tolerance, "largest tip error after the start-up [m]")
end

-- Lag of a backward difference: (f(t) - f(t - T)) / T = f'(t - T/2) + O(T^2), so T/2 for one
-- difference and T for the second difference of positions. The estimator above is exact for a
-- pure delay; 10 % covers the O(T^2) terms and the tracking feedback's tiny influence.
local function lag_check(expected_periods)
  return function(out, _, c)
    return osclab.expect.near(out.lag / out.period, expected_periods, c.tolerance * expected_periods,
                              "lag of the differenced qdd_d [control periods]")
  end
end

return osclab.lab{
  id       = "05_joint_space_ik",
  title    = "Lab 05: the joint-based architecture (inverse kinematics + joint computed torque)",
  handout  = "../docs/labs/05_joint_space_ik.md",
  starter  = "../starters/05_joint_space_ik.lua",
  solution = "../solutions/05_joint_space_ik.lua",

  functions = {
    { name = "inverse_kinematics", result = "vector", receives = "x: tip position (2), arm: {l1, l2}, elbow_up: boolean",
      returns = "q: joint angles (2), q2 <= 0 when elbow_up" },
    { name = "joint_velocity", result = "vector", receives = "q_d (2), xd_d (2), arm",
      returns = "qd_d = J(q_d)^-1 xd_d (2)" },
    { name = "joint_acceleration", result = "vector", receives = "q_d (2), qd_d (2), xdd_d (2), arm",
      returns = "qdd_d = J^-1 (xdd_d - Jdot qd_d) (2)" },
  },

  experiments = {
    { name = "ik_round_trip", controller = "-", task = "IK, 3 targets x 2 branches",
      uses = { "inverse_kinematics" }, params = { targets = VISIBLE_TARGETS, l1 = L1, l2 = L2, edge = false },
      run = ik_round_trip },
    { name = "rates", controller = "-", task = "J qd = xd, J qdd + Jdot qd = xdd",
      uses = { "joint_velocity", "joint_acceleration" }, params = { states = VISIBLE_STATES },
      run = rate_identities },
    { name = "circle_analytic", controller = "IK + computed torque", task = "circle, analytic qdd_d, 1 kHz",
      uses = { "inverse_kinematics", "joint_velocity", "joint_acceleration" },
      params = circle_params{ label = "analytic qdd_d" }, run = circle },
    { name = "circle_one_difference", controller = "IK + computed torque", task = "circle, qdd_d = diff(qd_d), 1 kHz",
      uses = { "inverse_kinematics", "joint_velocity" },
      params = circle_params{ mode = "one_difference", label = "qdd_d by one difference" }, run = circle },
    { name = "circle_positions", controller = "IK + computed torque", task = "circle, q_d only, 1 kHz",
      uses = { "inverse_kinematics" },
      params = circle_params{ mode = "positions", label = "positions only, two differences" }, run = circle },
    { name = "circle_analytic_100hz", controller = "IK + computed torque", task = "circle, analytic, 100 Hz",
      uses = { "inverse_kinematics", "joint_velocity", "joint_acceleration" },
      params = circle_params{ rate = 100, label = "analytic qdd_d, 100 Hz" }, run = circle },
    { name = "circle_positions_100hz", controller = "IK + computed torque", task = "circle, q_d only, 100 Hz",
      uses = { "inverse_kinematics" },
      params = circle_params{ rate = 100, mode = "positions", label = "positions only, 100 Hz" }, run = circle },
    { name = "circle_noisy", controller = "IK + computed torque", task = "circle, q_d only, 1 um noise",
      uses = { "inverse_kinematics" },
      params = circle_params{ mode = "positions", noise = 1e-6, seed = 5, label = "positions only, noisy reference" },
      run = circle },
    { name = "circle_elbow_down", controller = "IK + computed torque", task = "circle, elbow down",
      uses = { "inverse_kinematics", "joint_velocity", "joint_acceleration" },
      params = circle_params{ elbow_up = false, label = "elbow down, analytic" }, run = circle },
  },

  checks = {
    { name = "IK reaches the targets on both branches", experiment = "ik_round_trip", points = 2,
      tolerance = 1e-9,  -- closed-form IK and Simbody's FK agree to round-off (1e-15 m)
      message = "f(inverse_kinematics(x)) should return to x, for elbow_up = true and false",
      check = round_trip_check },
    { name = "IK picks the branch asked for", experiment = "ik_round_trip", points = 1,
      message = "elbow_up = true should give q2 < 0, elbow_up = false q2 > 0",
      check = branch_check },
    { name = "IK in all four quadrants (hidden)", experiment = "ik_round_trip", points = 1,
      visibility = "hidden", tolerance = 1e-9,
      params = { targets = HIDDEN_TARGETS, l1 = HIDDEN_ARM.l1, l2 = HIDDEN_ARM.l2, edge = EDGE_TARGETS },
      message = "IK should round-trip and pick the asked branch in every quadrant, folded and stretched, for another arm (l1 = 0.8 m, l2 = 0.5 m), and round-trip on the edges of its workspace",
      check = function(out, ref, c)
        local ok1, d1 = round_trip_check(out, ref, c)
        local ok2, d2 = branch_check(out)
        if ok1 and ok2 then return true, d1 .. "; " .. d2 end
        return false, (ok1 and "" or d1 .. "; ") .. (ok2 and "" or d2)
      end },
    { name = "joint_velocity solves J qd_d = xd_d", experiment = "rates", points = 1,
      tolerance = 1e-9,  -- relative; a 2 x 2 solve is exact to round-off
      message = "J(q_d) qd_d should equal xd_d",
      check = function(out, _, c)
        return osclab.expect.at_most(out.velocity, c.tolerance, "|J qd_d - xd_d| / |xd_d| (" .. out.velocity_case .. ")")
      end },
    { name = "joint_acceleration solves J qdd_d + Jdot qd_d = xdd_d", experiment = "rates", points = 2,
      tolerance = 1e-9,
      message = "J(q_d) qdd_d + Jdot(q_d, qd_d) qd_d should equal xdd_d (is the Jdot qd term there, with its sign?)",
      check = function(out, _, c)
        return osclab.expect.at_most(out.acceleration, c.tolerance,
          "|J qdd_d + Jdot qd_d - xdd_d| / |xdd_d| (" .. out.acceleration_case .. ")")
      end },
    { name = "rates at other states (hidden)", experiment = "rates", points = 1, visibility = "hidden",
      tolerance = 1e-9, params = { states = HIDDEN_STATES },
      message = "both identities should hold at other states, elbow up and down",
      check = function(out, _, c)
        -- (each helper returns two values: keep both, a call inside an argument list keeps one)
        local ok1, d1 = osclab.expect.at_most(out.velocity, c.tolerance, "|J qd_d - xd_d| / |xd_d|")
        local ok2, d2 = osclab.expect.at_most(out.acceleration, c.tolerance, "|J qdd_d + Jdot qd_d - xdd_d| / |xdd_d|")
        return osclab.expect.all(ok1, d1, ok2, d2)
      end },
    { name = "the circle is tracked with the analytic qdd_d", experiment = "circle_analytic", points = 2,
      -- The zero-order hold alone lags the tip by up to v T / 2 = 6e-4 m (v = 1.26 m/s); the
      -- reference's feedback keeps it below 2e-4 m. An acceleration error delta leaves about
      -- delta / Kp: a missing Jdot qd term (~1.5 rad/s^2) costs ~1e-2 m.
      tolerance = 1e-3,
      message = "with exact q_d, qd_d, qdd_d the tip should stay on the circle",
      check = tracking_check },
    { name = "elbow-down circle elsewhere (hidden)", experiment = "circle_elbow_down", points = 1,
      visibility = "hidden", tolerance = 1e-3,
      params = { centre = { -0.5, 1.0 }, radius = 0.35, period = 1.6 },
      message = "the elbow-down branch should track a circle in the second quadrant",
      check = tracking_check },
    { name = "theory: one difference lags by T/2", experiment = "circle_one_difference", points = 0,
      tolerance = 0.1, message = "a backward difference is the derivative half a period ago",
      check = lag_check(0.5) },
    { name = "theory: two differences of q_d lag by T", experiment = "circle_positions", points = 0,
      tolerance = 0.1, message = "a second backward difference is centred one period ago",
      check = lag_check(1.0) },
  },

  summary = function(outcomes)
    local lines = { "", "Differencing on the circle (after the first 0.25 s):",
      string.format("  %-34s %12s %12s %14s %10s %14s", "variant", "rms tip [m]", "max tip [m]",
                    "qdd_d rms err", "lag [T]", "chatter [N m]") }
    for _, name in ipairs{ "circle_analytic", "circle_one_difference", "circle_positions",
                           "circle_analytic_100hz", "circle_positions_100hz", "circle_noisy",
                           "circle_elbow_down" } do
      local o = outcomes[name]
      if o and o.rms_tip_error then
        lines[#lines + 1] = string.format("  %-34s %12.3e %12.3e %14.3e %10.3f %14.3e", o.result.label,
          o.rms_tip_error, o.max_tip_error, o.qdd_rms_error, o.lag / o.period, o.torque_chatter)
      end
    end
    return kit.plot_notes(outcomes, lines)   -- and a note for each experiment whose plots were skipped
  end,
}
