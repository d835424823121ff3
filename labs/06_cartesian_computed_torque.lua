-- Lab 06: Cartesian computed torque (lecture notes, section 5).
-- Handout: docs/labs/06_cartesian_computed_torque.md
--
-- The student writes Hx, Cx, Ex, the Cartesian computed-torque law, and Jdot qd by central
-- differences. References: Hx against the engine's Lambda = (J M^-1 J^T)^-1 (a second algorithm);
-- Cx and Ex through the dynamics identity Hx xdd + Cx + Ex = J^-T tau with xdd from the engine's
-- forward dynamics; closed-loop runs against theory (ex'' + Kv ex' + Kp ex = 0: straight-line
-- paths to a set point, each axis on its own closed form); Jdot qd against Simbody's.

local L1, L2 = 1.0, 1.0
local ARM = { l1 = L1, l2 = L2 }
local arm = osclab.two_link_arm{ l1 = L1, l2 = L2 }
-- Every run is a closed loop sampled at 1 kHz: the fixed-step Runge-Kutta-Nystrom integrator
-- (internal step 1 ms) agrees with the error-controlled default to 1e-8 there and is faster
-- (docs/performance.md).
local INTEGRATOR = "runge_kutta_nystrom4"
local kit = osclab.labkit   -- the lab helper library (docs/authoring.md)
local model_at, copy, draw = kit.model_at, kit.merge, kit.draw
local function ik(x) return kit.two_link_ik(x, L1, L2, "up") end   -- elbow up (q2 < 0)
local KP = 150                                   -- theory.md: Cartesian computed torque 150-225
local KV = 2 * math.sqrt(KP)                     -- critical damping


--- Largest distance of the recorded tip path from the chord start -> target.
local function chord_deviation(res, target)
  local x = res:channel("x")
  local a, b = vec{ x[1][1], x[1][2] }, vec(target)
  local u = (b - a) / (b - a):norm()
  local worst = 0
  for k = 1, #x do
    local d = vec{ x[k][1], x[k][2] } - a
    worst = math.max(worst, math.abs(d[1] * u[2] - d[2] * u[1]))
  end
  return worst, (b - a):norm()
end

--- Largest |x_i(t) - x_i,closed form(t)| over both axes, relative to the step: each axis from
--- rest obeys e_i = e_i(0) (1 + w_i t) exp(-w_i t), w_i = sqrt(Kp_i) (critical damping).
local function closed_form_deviation(res, target, kp)
  local t, x = res:channel("t"), res:channel("x")
  local e0 = { target[1] - x[1][1], target[2] - x[1][2] }
  local step = math.sqrt(e0[1] ^ 2 + e0[2] ^ 2)
  local worst, at = 0, 0
  for k = 1, #t do
    for i = 1, 2 do
      local w = math.sqrt(kp[i])
      local e = e0[i] * (1 + w * t[k]) * math.exp(-w * t[k])
      local d = math.abs((target[i] - x[k][i]) - e) / step
      if d > worst then worst, at = d, t[k] end
    end
  end
  return worst, at
end

--- The closed form of each axis, e_i(t) = e_i(0) (1 + w_i t) exp(-w_i t), at the run's samples:
--- the dashed reference curve of the error plot.
local function closed_form_curve(res, target, kp)
  local t, x = res:channel("t"), res:channel("x")
  local rows = {}
  for k = 1, #t do
    local row = {}
    for i = 1, 2 do
      local w = math.sqrt(kp[i])
      row[i] = (target[i] - x[1][i]) * (1 + w * t[k]) * math.exp(-w * t[k])
    end
    rows[k] = row
  end
  return { t = t, y = mat(rows), label = "closed form" }
end

-- ---- Experiments -----------------------------------------------------------------------------

--- Experiment 1: the student's Hx, Cx, Ex at sampled states.
local function dynamics(student, p, _)
  local worst_h, worst_id, case_h, case_id = 0, 0, "", ""
  for i, s in ipairs(p.states) do
    local tau = vec(s.tau)
    local model = model_at(arm, vec(s.q), vec(s.qd), tau)
    local J = model.J
    local d = student.task_space_dynamics(model.M, model.Cqd, model.g, J, model.Jdqd)
    local Lambda = model.Lambda
    local eh = (d.Hx - Lambda):norm() / Lambda:norm()
    if not (eh <= worst_h) then worst_h, case_h = eh, string.format("state %d: Hx = %s, Lambda = %s", i,
      (tostring(d.Hx):gsub("%s+", " ")), (tostring(Lambda):gsub("%s+", " "))) end
    -- Hx xdd + Cx + Ex = F = J^-T tau for the xdd the plant's dynamics give under tau.
    local xdd = J * model.qdd + model.Jdqd
    local F = J:transpose():solve(tau)
    local r = Lambda * xdd + d.Cx + d.Ex - F    -- Lambda: so a wrong Hx does not count twice
    local eid = r:norm() / F:norm()
    if not (eid <= worst_id) then worst_id, case_id = eid, string.format("state %d: Lambda xdd + Cx + Ex - J^-T tau = %s", i, tostring(r)) end
  end
  return { hx = worst_h, hx_case = case_h, identity = worst_id, identity_case = case_id }
end

local function run_cct(student, p, trajectory, q0, label)
  return osclab.simulate{ integrator = INTEGRATOR,
    plant = arm, model = arm,
    controller = student.cartesian_computed_torque, gains = { kp = vec(p.kp), kv = vec(p.kv) },
    trajectory = trajectory, q0 = q0, duration = p.duration, rate = 1000, label = label,
  }
end

--- Experiments 2 and 4: from rest to a set point; the student's path beside joint PD + g and
--- the Jacobian transpose (the lab's comparison runs, built-in controllers).
local function set_point(student, p, run)
  local skipped = {}                   -- why plots could not be drawn, if they could not
  local q0 = vec(p.q0)
  local res = run_cct(student, p, osclab.set_point{ x = vec(p.target) }, q0,
                      string.format("Cartesian CT, Kp = (%g, %g)", p.kp[1], p.kp[2]))
  local dev, dist = chord_deviation(res, p.target)
  local cf, cf_t = closed_form_deviation(res, p.target, p.kp)
  local out = { result = res, deviation = dev / dist, distance = dist, closed_form = cf, closed_form_t = cf_t }
  if p.compare then
    local pd = osclab.simulate{ integrator = INTEGRATOR, plant = arm, model = arm, q0 = q0, duration = p.duration,
      controller = osclab.joint_pd{ kp = 100, kv = 20, gravity_compensation = true },
      trajectory = osclab.set_point{ q = ik(p.target) }, label = "joint PD + g" }
    local jt = osclab.simulate{ integrator = INTEGRATOR, plant = arm, model = arm, q0 = q0, duration = p.duration,
      controller = osclab.jacobian_transpose{ stiffness = 400, damping = 40, joint_damping = 0.5,
                                              gravity_compensation = true },
      trajectory = osclab.set_point{ x = vec(p.target) }, label = "Jacobian transpose + g" }
    out.pd_deviation = chord_deviation(pd, p.target) / dist
    out.jt_deviation = chord_deviation(jt, p.target) / dist
    skipped[#skipped + 1] = draw(run, function()
      osclab.plot_xy{ results = { res, pd, jt }, target = vec(p.target),
                      title = "From rest to a set point: three tip paths", file = run.name .. "_xy.png" }
    end)
  end
  skipped[#skipped + 1] = draw(run, function()
    if not p.compare then
      res:plot_xy{ title = res.label .. ": the tip's path", target = vec(p.target), file = run.name .. "_xy.png" }
    end
    res:plot{ "e", title = "Task error x_d - x against its closed form e(0) (1 + wn t) exp(-wn t)", file = run.name .. "_error.png",
              reference = closed_form_curve(res, p.target, p.kp) }
    res:plot{ "tau_cmd", title = "Commanded torques", file = run.name .. "_tau.png" }
    res:csv(run.name .. ".csv")
  end)
  out.plots_skipped = skipped[1]
  return out
end

--- Experiment 3: a straight line with quintic timing, tracked; the same without Jdot qd (the
--- lab's own law with the term dropped), and the built-in controller with each Jdot source.
local function line(student, p, run)
  local skipped = {}                   -- why plots could not be drawn, if they could not
  local traj = osclab.straight_line{ from = vec(p.from), to = vec(p.to), duration = p.move_time }
  local q0 = ik(p.from)
  local res = run_cct(student, p, traj, q0, "Cartesian computed torque")
  local kp, kv = vec(p.kp), vec(p.kv)
  local no_jdot = osclab.simulate{ integrator = INTEGRATOR, plant = arm, model = arm, trajectory = traj, q0 = q0,
    duration = p.duration, label = "without Jdot qd",
    controller = function(ctx)
      local J, Lambda = ctx.J, ctx.Lambda
      local JbarT = Lambda * J * ctx.M:inverse()
      local Fp = ctx.xdd_d + kv:cmul(ctx.xd_d - ctx.xdot) + kp:cmul(ctx.x_d - ctx.x)
      return J:transpose() * (Lambda * Fp + JbarT * ctx.Cqd + JbarT * ctx.g)   -- no -Lambda Jdot qd
    end }
  local out = { result = res, no_jdot_max_error = no_jdot.max_error, sources = {} }
  local base
  for _, src in ipairs{ "simbody", "finite_difference", "auto_diff" } do
    local r = osclab.simulate{ integrator = INTEGRATOR, plant = arm, model = arm, trajectory = traj, q0 = q0, duration = p.duration,
      controller = osclab.cartesian_computed_torque{ kp = kp, kv = kv, jdot = src }, label = "Jdot: " .. src }
    local x = r:channel("x")
    base = base or x
    local worst = 0
    for k = 1, #x do worst = math.max(worst, math.abs(x[k][1] - base[k][1]), math.abs(x[k][2] - base[k][2])) end
    out.sources[#out.sources + 1] = { name = src, max_error = r.max_error, vs_simbody = worst,
                                      wall_seconds = r.wall_seconds }
  end
  skipped[#skipped + 1] = draw(run, function()
    osclab.plot{ results = { res, no_jdot }, channel = "e", title = "Tracking the line: with and without Jdot qd",
                 file = run.name .. "_error.png" }
    res:plot_xy{ title = "Straight line with quintic timing", file = run.name .. "_xy.png" }
    res:csv(run.name .. ".csv")
  end)
  out.plots_skipped = skipped[1]
  return out
end

--- Experiment 5: the student's central difference against Simbody's Jdot qd, h from 1e-1 to 1e-12.
local function jdot(student, p, _)
  local hs, errors = {}, {}
  for e = 1, 12 do hs[e] = 10 ^ -e; errors[e] = 0 end
  for _, s in ipairs(p.states) do
    local q, qd = vec(s.q), vec(s.qd)
    local exact = model_at(arm, q, qd).Jdqd
    for e, h in ipairs(hs) do
      local got = student.jdot_qd_finite_difference(q, qd, h, ARM)
      errors[e] = math.max(errors[e], (got - exact):norm() / exact:norm())
    end
  end
  return { h = hs, errors = errors, at_1e5 = errors[5], ratio = errors[2] / errors[3] }
end

-- ---- Parameters ------------------------------------------------------------------------------

local GAINS = { kp = { KP, KP }, kv = { KV, KV } }
local SET_POINT = copy(GAINS, { q0 = { 1.5, -1.2 }, target = { 1.3, 0.9 }, duration = 1.5, compare = true })
local STATES = {
  { q = { 0.4, 1.1 }, qd = { 0.7, -1.3 }, tau = { 3.0, -2.0 } },
  { q = { 1.2, -0.9 }, qd = { -1.5, 2.2 }, tau = { -10.0, 4.0 } },
}
local HIDDEN_STATES = {
  { q = { -2.0, 0.5 }, qd = { 2.0, 3.0 }, tau = { 20.0, 1.0 } },
  { q = { 2.5, -2.4 }, qd = { -0.4, -1.1 }, tau = { 0.0, -6.0 } },
}

-- ---- Checks ----------------------------------------------------------------------------------

-- Tolerances of the closed-loop checks. The reference (1 kHz, zero-order hold) leaves the chord
-- by 6e-5 of the distance and follows the continuous closed form to 2e-3 of the step (see the
-- summary); the smallest modelling mistake (C qd left out of Cx) leaves the chord by 2.5e-2 and
-- the closed form by 3e-2. 5e-4 and 1e-2 sit between, with margin on both sides.
local STRAIGHT, CLOSED_FORM = 5e-4, 1e-2

local function straight_check(out, _, c)
  local ok, detail = osclab.expect.completed(out.result)
  if not ok then return false, detail end
  return osclab.expect.at_most(out.deviation, c.tolerance,
    string.format("largest distance from the chord / distance (%.3f m)", out.distance))
end

local function closed_form_check(out, _, c)
  local ok, detail = osclab.expect.completed(out.result)
  if not ok then return false, detail end
  return osclab.expect.at_most(out.closed_form, c.tolerance,
    string.format("largest |e_i - e_i(0) (1 + w_i t) exp(-w_i t)| / |e(0)| (at t = %.3f s)", out.closed_form_t))
end

return osclab.lab{
  id       = "06_cartesian_computed_torque",
  title    = "Lab 06: Cartesian computed torque (Hx, Cx, Ex; straight lines; Jdot qd three ways)",
  handout  = "../docs/labs/06_cartesian_computed_torque.md",
  starter  = "../starters/06_cartesian_computed_torque.lua",
  solution = "../solutions/06_cartesian_computed_torque.lua",

  functions = {
    { name = "task_space_dynamics", result = "table", receives = "M (2x2), Cqd (2), g (2), J (2x2), Jdqd (2)",
      returns = "{ Hx = mat, Cx = vec, Ex = vec }" },
    { name = "cartesian_computed_torque", result = "vector", receives = "ctx: x, xdot, x_d, xd_d, xdd_d, M, Cqd, g, J, Jdqd, gains.kp, gains.kv",
      returns = "tau: joint torques (2)" },
    { name = "jdot_qd_finite_difference", result = "vector", receives = "q (2), qd (2), h [s], arm: {l1, l2}",
      returns = "Jdot qd by central differences (2)", points = 2 },
  },

  experiments = {
    { name = "dynamics", controller = "-", task = "Hx, Cx, Ex at 2 states", uses = { "task_space_dynamics" },
      params = { states = STATES }, run = dynamics },
    { name = "set_point", controller = "Cartesian CT", task = "set point from rest",
      uses = { "task_space_dynamics", "cartesian_computed_torque" }, params = SET_POINT, run = set_point },
    { name = "line", controller = "Cartesian CT", task = "straight line, quintic, 1 s",
      uses = { "task_space_dynamics", "cartesian_computed_torque" },
      params = copy(GAINS, { from = { 1.5, -0.3 }, to = { 0.6, 1.2 }, move_time = 1.0, duration = 1.5 }),
      run = line },
    { name = "unequal_gains", controller = "Cartesian CT", task = "set point, Kp = (150, 40)",
      uses = { "task_space_dynamics", "cartesian_computed_torque" },
      params = copy(SET_POINT, { kp = { 150, 40 }, kv = { 2 * math.sqrt(150), 2 * math.sqrt(40) },
                                 compare = false, duration = 2.0 }),
      run = set_point },
    { name = "jdot", controller = "-", task = "Jdot qd by central differences",
      uses = { "jdot_qd_finite_difference" }, params = { states = STATES }, run = jdot },
  },

  checks = {
    { name = "Hx equals (J M^-1 J^T)^-1", experiment = "dynamics", points = 2, tolerance = 1e-9,
      message = "Hx = J^-T M J^-1 should equal the engine's Lambda = (J M^-1 J^T)^-1",
      check = function(out, _, c)
        return osclab.expect.at_most(out.hx, c.tolerance, "|Hx - Lambda| / |Lambda| (" .. out.hx_case .. ")")
      end },
    { name = "Cx and Ex close the dynamics at the tip", experiment = "dynamics", points = 2, tolerance = 1e-9,
      message = "Lambda xdd + Cx + Ex should equal J^-T tau for the xdd the arm has under tau",
      check = function(out, _, c)
        return osclab.expect.at_most(out.identity, c.tolerance, "relative residual (" .. out.identity_case .. ")")
      end },
    { name = "task-space dynamics at other states (hidden)", experiment = "dynamics", points = 1,
      visibility = "hidden", tolerance = 1e-9, params = { states = HIDDEN_STATES },
      message = "Hx, Cx and Ex should hold at other states, elbow up and down, fast",
      check = function(out, _, c)
        local ok1, d1 = osclab.expect.at_most(out.hx, c.tolerance, "|Hx - Lambda| / |Lambda|")
        local ok2, d2 = osclab.expect.at_most(out.identity, c.tolerance, "dynamics residual")
        return osclab.expect.all(ok1, d1, ok2, d2)
      end },
    { name = "set point: the tip moves on a straight line", experiment = "set_point", points = 2,
      tolerance = STRAIGHT, message = "from rest, ex(t) = ex(0) s(t): the tip should stay on the chord",
      check = straight_check },
    { name = "set point: the error follows the closed form", experiment = "set_point", points = 1,
      tolerance = CLOSED_FORM, message = "each axis should follow e(0) (1 + wn t) exp(-wn t)",
      check = closed_form_check },
    { name = "set point elsewhere with Kp = 225 (hidden)", experiment = "set_point", points = 2,
      visibility = "hidden", tolerance = STRAIGHT,
      params = { q0 = { -0.4, 1.8 }, target = { 0.2, 1.5 }, kp = { 225, 225 }, kv = { 30, 30 }, compare = false },
      message = "a straight path and the closed form with the gains given (Kp = 225, Kv = 30)",
      check = function(out, ref, c)
        local ok1, d1 = straight_check(out, ref, c)
        local ok2, d2 = closed_form_check(out, ref, { tolerance = CLOSED_FORM })
        return osclab.expect.all(ok1, d1, ok2, d2)
      end },
    { name = "the line is tracked", experiment = "line", points = 1, tolerance = 1e-3,
      -- The reference stays below 3e-4 m (the zero-order hold at peak speed 1.9 m/s); without
      -- Jdot qd or C qd the error is 3e-2 to 6e-2 m.
      message = "the tip should stay within 1 mm of the moving target",
      check = function(out, _, c)
        local ok, detail = osclab.expect.completed(out.result)
        if not ok then return false, detail end
        return osclab.expect.at_most(out.result.max_error, c.tolerance, "largest tracking error [m]")
      end },
    { name = "unequal gains: each axis on its own closed form", experiment = "unequal_gains", points = 1,
      tolerance = CLOSED_FORM, message = "with Kp = (150, 40), x and y should converge at their own rates",
      check = closed_form_check },
    { name = "finite difference: accurate at h = 1e-5", experiment = "jdot", points = 1, tolerance = 1e-8,
      -- central: truncation ~ h^2 |d3x/dt3| ~ 1e-10, round-off ~ eps / h ~ 1e-11
      message = "(J(q + h qd) - J(q - h qd)) qd / (2h) should be within 1e-8 (relative) of Jdot qd",
      check = function(out, _, c)
        return osclab.expect.at_most(out.at_1e5, c.tolerance, "relative error at h = 1e-5")
      end },
    { name = "finite difference: the error falls as h^2", experiment = "jdot", points = 1, tolerance = 0.3,
      message = "a central difference: h 10x smaller, error 100x smaller (a one-sided one gives 10x)",
      check = function(out, _, c)
        local log_ratio = math.log(out.ratio, 10)
        return osclab.expect.near(log_ratio, 2, c.tolerance, "log10(error(h = 1e-2) / error(h = 1e-3))")
      end },
  },

  summary = function(o)
    local lines = {}
    local sp = o.set_point
    if sp and sp.pd_deviation then
      lines[#lines + 1] = "Set point: largest distance of the tip from the chord / distance"
      lines[#lines + 1] = string.format("  Cartesian computed torque %.2e   joint PD + g %.2e   Jacobian transpose %.2e",
                                        sp.deviation, sp.pd_deviation, sp.jt_deviation)
      lines[#lines + 1] = string.format("  your error against e(0) (1 + wn t) exp(-wn t): within %.2e of the step", sp.closed_form)
    end
    local ug = o.unequal_gains
    if ug and ug.deviation then
      lines[#lines + 1] = string.format("  with Kp = (150, 40): %.2e (the path bends)", ug.deviation)
    end
    local l = o.line
    if l and l.sources then
      lines[#lines + 1] = string.format("Line: largest tracking error %.2e m; without Jdot qd %.2e m",
                                        l.result.max_error, l.no_jdot_max_error)
      lines[#lines + 1] = "Built-in controller with each Jdot qd source (largest tip difference from Simbody's run, run time):"
      for _, s in ipairs(l.sources) do
        lines[#lines + 1] = string.format("  %-18s %.2e m   %.3f s", s.name, s.vs_simbody, s.wall_seconds or 0 / 0)
      end
    end
    local j = o.jdot
    if j and j.errors then
      lines[#lines + 1] = "Your central difference, relative error against Simbody's Jdot qd:"
      local row = {}
      for e = 1, #j.h do row[#row + 1] = string.format("h=1e-%d: %.1e", e, j.errors[e]) end
      lines[#lines + 1] = "  " .. table.concat(row, "  ", 1, 6)
      lines[#lines + 1] = "  " .. table.concat(row, "  ", 7, #row)
    end
    return kit.plot_notes(o, lines)   -- and a note for each experiment whose plots were skipped
  end,
}
