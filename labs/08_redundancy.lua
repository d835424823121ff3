-- Lab 08: redundancy, the three-link planar arm; Lambda = (J M^-1 J^T)^-1 for a 2 x 3 J and
-- dynamically consistent null-space posture control (Khatib 1987). Beyond the lecture notes.
-- Handout: docs/labs/08_redundancy.md
--
-- References: Lambda against the engine's (Simbody's M and J, the engine's own inverse); Jbar
-- and N^T through their defining properties (J Jbar = I, M Jbar = J^T Lambda, J M^-1 N^T = 0,
-- N^T N^T = N^T); closed loop against theory: with a perfect model the tip error obeys
-- ex'' + Kv ex' + Kp ex = 0 whatever the posture does, and at rest N^T M (q_p - q) = 0.

local arm = osclab.three_link_arm{}           -- links 1.0, 0.8, 0.6 m; rods 1.0, 0.8, 0.6 kg
-- Every run is a closed loop sampled at 1 kHz: the fixed-step Runge-Kutta-Nystrom integrator
-- (internal step 1 ms) agrees with the error-controlled default to 1e-8 there and is faster
-- (docs/performance.md).
local INTEGRATOR = "runge_kutta_nystrom4"
local kit = osclab.labkit   -- the lab helper library (docs/authoring.md)
local model_at, copy, draw = kit.model_at, kit.merge, kit.draw
local KP = 150
local KV = 2 * math.sqrt(KP)


local function gains_of(p)
  return { kp = vec{ p.kp, p.kp }, kv = vec{ p.kv, p.kv }, posture = vec(p.posture),
           posture_kp = p.posture_kp, posture_kv = p.posture_kv }
end

-- ---- Experiments -----------------------------------------------------------------------------

--- Experiment 1: the three functions at sampled states, through their defining properties.
--- Each function gets the engine's inputs (not the student's previous outputs), so one mistake
--- costs one check.
local function properties(student, p, _)
  local worst = { lambda = 0, jbar = 0, consistency = 0, idempotence = 0, rank = 0 }
  for _, q in ipairs(p.states) do
    local model = model_at(arm, vec(q))
    local J, M, Lambda = model.J, model.M, model.Lambda
    local L = student.task_inertia(J, M)
    worst.lambda = math.max(worst.lambda, (L - Lambda):norm() / Lambda:norm())
    local Jbar = student.dynamically_consistent_inverse(J, M, Lambda)
    local right_inverse = (J * Jbar - mat.identity(2)):norm()
    local weighted = (M * Jbar - J:transpose() * Lambda):norm() / (J:transpose() * Lambda):norm()
    worst.jbar = math.max(worst.jbar, right_inverse, weighted)
    local exact_jbar = M:solve(J:transpose()) * Lambda
    local NT = student.null_space_projector(J, exact_jbar)
    worst.consistency = math.max(worst.consistency, (J * M:solve(NT)):norm() / (J * M:inverse()):norm())
    worst.idempotence = math.max(worst.idempotence, (NT * NT - NT):norm())
    -- A projector's trace is its rank: n - m = 1 (this rules out N^T = 0, which is "consistent").
    worst.rank = math.max(worst.rank, math.abs(NT:trace() - 1))
  end
  return worst
end

--- Largest tip distance from a fixed point over a run, and N^T M (q_p - q) at its end.
local function posture_residual(p, res)
  local q = res.final_q
  local model = model_at(arm, q)
  local J, M = model.J, model.M
  local Jbar = M:solve(J:transpose()) * model.Lambda
  local NT = mat.identity(3) - J:transpose() * Jbar:transpose()
  return (NT * (M * (vec(p.posture) - q))):norm()
end

--- Experiment 2: hold the tip while the posture controller reconfigures the arm.
local function posture_hold(student, p, run)
  local skipped = {}                   -- why plots could not be drawn, if they could not
  local q0 = vec(p.q0)
  local hold = model_at(arm, q0).x
  local res = osclab.simulate{ integrator = INTEGRATOR,
    plant = arm, model = arm, controller = student.redundant_controller, gains = gains_of(p),
    trajectory = osclab.set_point{ x = hold }, q0 = q0, duration = p.duration, label = "dynamically consistent N^T",
  }
  -- The same with the projector built from the pseudo-inverse (the lab's own law, for contrast).
  local pinv = osclab.simulate{ integrator = INTEGRATOR,
    plant = arm, model = arm, trajectory = osclab.set_point{ x = hold }, q0 = q0, duration = p.duration,
    label = "pseudo-inverse projector",
    controller = function(ctx)
      local J, M, Lambda, G = ctx.J, ctx.M, ctx.Lambda, gains_of(p)
      local JbarT = Lambda * J * M:inverse()
      local Fstar = G.kv:cmul(ctx.xd_d - ctx.xdot) + G.kp:cmul(ctx.x_d - ctx.x)
      local F = Lambda * Fstar + JbarT * ctx.Cqd - Lambda * ctx.Jdqd + JbarT * ctx.g
      local Jt = J:transpose()
      local NT_pinv = mat.identity(3) - Jt * (J * Jt):inverse() * J     -- I - J^T (J^+)^T
      local tau0 = M * (G.posture_kp * (G.posture - ctx.q) - G.posture_kv * ctx.qd) + ctx.g
      return Jt * F + NT_pinv * tau0
    end,
  }
  local qs = res:channel("q")
  local moved = 0
  for i = 1, 3 do moved = math.max(moved, math.abs(qs[#qs][i] - qs[1][i])) end
  skipped[#skipped + 1] = draw(run, function()
    res:plot_xy{ title = "Posture control with the tip held: the links move, the tip stays", target = hold,
                 file = run.name .. "_xy.png" }
    pinv:plot_xy{ title = "The same with the pseudo-inverse projector: the tip is pushed off", target = hold,
                  file = run.name .. "_pinv_xy.png" }
    osclab.plot{ results = { res, pinv }, channel = "e", title = "Tip error while the posture moves [m]",
                 file = run.name .. "_tip_error.png" }
    osclab.plot{ results = { res, pinv }, channel = "q", title = "Joint angles [rad]", file = run.name .. "_q.png" }
    res:csv(run.name .. ".csv")
    pinv:csv(run.name .. "_pinv.csv")
  end)
  return { plots_skipped = skipped[1], result = res, tip_motion = res.max_error, joint_motion = moved,
           residual = posture_residual(p, res), pinv_tip_motion = pinv.max_error }
end

--- Experiment 4: from rest to a new tip target while the posture settles; the tip error against
--- e(0) (1 + wn t) exp(-wn t) on each axis.
local function set_point(student, p, run)
  local skipped = {}                   -- why plots could not be drawn, if they could not
  local res = osclab.simulate{ integrator = INTEGRATOR,
    plant = arm, model = arm, controller = student.redundant_controller, gains = gains_of(p),
    trajectory = osclab.set_point{ x = vec(p.target) }, q0 = vec(p.q0), duration = p.duration,
    label = "task set point + posture",
  }
  local t, x = res:channel("t"), res:channel("x")
  local e0 = { p.target[1] - x[1][1], p.target[2] - x[1][2] }
  local step = math.sqrt(e0[1] ^ 2 + e0[2] ^ 2)
  local w = math.sqrt(p.kp)
  local worst, at = 0, 0
  for k = 1, #t do
    for i = 1, 2 do
      local d = math.abs((p.target[i] - x[k][i]) - e0[i] * (1 + w * t[k]) * math.exp(-w * t[k])) / step
      if d > worst then worst, at = d, t[k] end
    end
  end
  skipped[#skipped + 1] = draw(run, function()
    res:plot_xy{ title = "Tip to a set point, posture in the null space", target = vec(p.target),
                 file = run.name .. "_xy.png" }
    res:plot{ "e", title = "Tip error x_d - x (closed form: e0 (1 + wn t) exp(-wn t))", file = run.name .. "_error.png" }
    res:plot{ "q", title = "Joint angles", file = run.name .. "_q.png" }
    res:csv(run.name .. ".csv")
  end)
  return { plots_skipped = skipped[1], result = res, closed_form = worst, closed_form_t = at, residual = posture_residual(p, res) }
end

--- Experiment 5: the tip on a circle, with posture control and without (posture gains zero).
local function circle(student, p, run)
  local skipped = {}                   -- why plots could not be drawn, if they could not
  -- The posture to keep is the one the arm starts in (p.posture == "start") or a given one.
  local traj = osclab.circle{ centre = vec(p.centre), radius = p.radius, period = p.period }
  local x0, xd0 = traj:at(0)
  -- Start on the circle, at its speed: the last link at angle p.phi, the first two by the
  -- two-link IK (elbow up) of the wrist point; qd0 the least-squares joint rates J^+ xd0.
  local l1, l2, l3 = 1.0, 0.8, 0.6
  local wx, wy = x0[1] - l3 * math.cos(p.phi), x0[2] - l3 * math.sin(p.phi)
  local c2 = (wx * wx + wy * wy - l1 * l1 - l2 * l2) / (2 * l1 * l2)
  local s2 = -math.sqrt(1 - c2 * c2)
  local q1 = math.atan(wy, wx) - math.atan(l2 * s2, l1 + l2 * c2)
  local q2 = math.atan(s2, c2)
  local q0 = vec{ q1, q2, p.phi - q1 - q2 }
  local start = model_at(arm, q0)
  local qd0 = start.J:pinv() * xd0
  if p.posture == "start" then p.posture = { q0[1], q0[2], q0[3] } end
  local with = osclab.simulate{ integrator = INTEGRATOR, plant = arm, model = arm, controller = student.redundant_controller, gains = gains_of(p),
    trajectory = traj, q0 = q0, qd0 = qd0, duration = p.duration, label = "with posture control" }
  local free = osclab.simulate{ integrator = INTEGRATOR, plant = arm, model = arm, controller = student.redundant_controller,
    gains = copy(gains_of(p), { posture_kp = 0, posture_kv = 0 }),
    trajectory = traj, q0 = q0, qd0 = qd0,
    duration = p.duration, label = "without posture control" }
  local function after(res, t0)
    local t, e = res:channel("t"), res:channel("e")
    local worst = 0
    for k = 1, #t do
      if t[k] >= t0 then worst = math.max(worst, math.sqrt(e[k][1] ^ 2 + e[k][2] ^ 2)) end
    end
    return worst
  end
  local function drift(res)
    local q = res:channel("q")
    local lo, hi = math.huge, -math.huge
    for k = 1, #q do lo, hi = math.min(lo, q[k][3]), math.max(hi, q[k][3]) end
    return hi - lo
  end
  skipped[#skipped + 1] = draw(run, function()
    osclab.plot{ results = { with, free }, channel = "q", title = "Joint angles on the circle: with and without posture control",
                 file = run.name .. "_q.png" }
    osclab.plot_xy{ results = { with, free }, title = "The tip on the circle", file = run.name .. "_xy.png" }
    with:csv(run.name .. ".csv")
  end)
  return { plots_skipped = skipped[1], result = with, tracking = after(with, p.settle), free_tracking = after(free, p.settle),
           q3_range = drift(with), free_q3_range = drift(free), start_gap = (x0 - start.x):norm() }
end

-- ---- Parameters ------------------------------------------------------------------------------

local BASE = { kp = KP, kv = KV, posture_kp = 25, posture_kv = 10 }
local STATES = { { 0.3, 1.2, -0.8 }, { -0.5, 1.6, 0.9 }, { 1.1, -0.7, -1.3 } }
local HIDDEN_STATES = { { 2.4, -1.9, 0.4 }, { -1.2, 0.3, 2.2 } }
local HOLD = copy(BASE, { q0 = { 0.3, 1.2, -0.8 }, posture = { 0.9, 0.4, 0.6 }, duration = 3.0 })
local SET_POINT = copy(BASE, { q0 = { 0.3, 1.2, -0.8 }, target = { 1.0, 1.3 }, posture = { 0.6, 0.9, -0.3 },
                               duration = 2.0 })
local CIRCLE = copy(BASE, { phi = 0.3, centre = { 1.1, 0.6 }, radius = 0.3, period = 2.0,
                            posture = "start", duration = 4.0, settle = 0.5 })

-- ---- Checks ----------------------------------------------------------------------------------

-- Property checks are identities of linear algebra: round-off only (1e-9, relative).
local function at_most(field, what)
  return function(out, _, c) return osclab.expect.at_most(out[field], c.tolerance, what) end
end

-- Closed-loop tolerances. With a perfect model the decoupling is exact at each sample; between
-- samples (1 kHz zero-order hold) the tip drifts while the joints swing by up to 1 rad: 6e-5 m
-- in the reference. The pseudo-inverse projector moves the tip by 0.3 m. The closed form holds
-- to 3e-3 of the step in the reference (as in lab 06). At rest |N^T M (q_p - q)| is 5e-7 in
-- the reference after 3 s (the posture converges exponentially); without g in tau0 it is N^T g.
local HOLD_TOL, CLOSED_FORM, RESIDUAL = 5e-4, 1e-2, 1e-3

local function completed_and(field, what)
  return function(out, _, c)
    local ok, detail = osclab.expect.completed(out.result)
    if not ok then return false, detail end
    return osclab.expect.at_most(out[field], c.tolerance, what)
  end
end

return osclab.lab{
  id       = "08_redundancy",
  title    = "Lab 08: redundancy (three-link arm, Lambda for a 2 x 3 J, null-space posture control)",
  handout  = "../docs/labs/08_redundancy.md",
  starter  = "../starters/08_redundancy.lua",
  solution = "../solutions/08_redundancy.lua",

  functions = {
    { name = "task_inertia", result = "matrix", receives = "J (2x3), M (3x3)", returns = "Lambda (2x2)" },
    { name = "dynamically_consistent_inverse", result = "matrix", receives = "J, M, Lambda", returns = "Jbar (3x2)" },
    { name = "null_space_projector", result = "matrix", receives = "J, Jbar", returns = "N^T (3x3)" },
    { name = "redundant_controller", result = "vector", receives = "ctx: q, qd, x, xdot, x_d, xd_d, xdd_d, M, Cqd, g, J, Jdqd, gains",
      returns = "tau (3)" },
  },

  experiments = {
    { name = "properties", controller = "-", task = "Lambda, Jbar, N^T at 3 states",
      uses = { "task_inertia", "dynamically_consistent_inverse", "null_space_projector" },
      params = { states = STATES }, run = properties },
    { name = "posture_hold", controller = "task + posture", task = "tip held, posture moves",
      uses = { "redundant_controller" }, params = HOLD, run = posture_hold },
    { name = "set_point", controller = "task + posture", task = "tip set point from rest",
      uses = { "redundant_controller" }, params = SET_POINT, run = set_point },
    { name = "circle", controller = "task + posture", task = "tip on a circle",
      uses = { "redundant_controller" }, params = CIRCLE, run = circle },
  },

  checks = {
    { name = "Lambda = (J M^-1 J^T)^-1", experiment = "properties", points = 2, tolerance = 1e-9,
      message = "task_inertia should equal the engine's Lambda", check = at_most("lambda", "|Lambda - Lambda_engine| / |Lambda_engine|") },
    { name = "Jbar is the mass-weighted right inverse", experiment = "properties", points = 1, tolerance = 1e-9,
      message = "J Jbar should be I and M Jbar should equal J^T Lambda",
      check = at_most("jbar", "max(|J Jbar - I|, |M Jbar - J^T Lambda| / |J^T Lambda|)") },
    { name = "N^T is dynamically consistent", experiment = "properties", points = 2, tolerance = 1e-9,
      message = "J M^-1 N^T should vanish, N^T N^T should equal N^T, and N^T should have rank n - m = 1",
      check = function(out, _, c)
        local ok1, d1 = osclab.expect.at_most(out.consistency, c.tolerance, "|J M^-1 N^T| / |J M^-1|")
        local ok2, d2 = osclab.expect.at_most(out.idempotence, c.tolerance, "|N^T N^T - N^T|")
        local ok3, d3 = osclab.expect.at_most(out.rank, c.tolerance, "|trace(N^T) - (n - m)|")
        return osclab.expect.all(ok1, d1, ok2, d2, ok3, d3)
      end },
    { name = "properties at other states (hidden)", experiment = "properties", points = 1,
      visibility = "hidden", tolerance = 1e-9, params = { states = HIDDEN_STATES },
      message = "Lambda, Jbar and N^T should hold at other configurations",
      check = function(out, _, c)
        local ok = out.lambda <= c.tolerance and out.jbar <= c.tolerance and out.consistency <= c.tolerance
                   and out.idempotence <= c.tolerance and out.rank <= c.tolerance
        return ok, string.format("Lambda %.1e, Jbar %.1e, J M^-1 N^T %.1e, N^T N^T - N^T %.1e, rank %.1e (each <= %.0e)",
                                 out.lambda, out.jbar, out.consistency, out.idempotence, out.rank, c.tolerance)
      end },
    { name = "the tip holds while the posture moves", experiment = "posture_hold", points = 2, tolerance = HOLD_TOL,
      message = "posture torques N^T tau0 must not move the tip",
      check = completed_and("tip_motion", "largest tip distance from where it started [m]") },
    { name = "the posture settles where N^T M (q_p - q) = 0", experiment = "posture_hold", points = 1,
      tolerance = RESIDUAL,
      message = "at rest the null-space part of the posture error should vanish (is g in tau0?), in the reference's pose",
      -- N^T M (q_p - q) also vanishes at the far end of the self-motion, where a posture law of
      -- the wrong sign (q - q_p) settles: the pose must be the reference's (it converges to 1e-6).
      check = function(out, ref, c)
        return osclab.expect.all(completed_and("residual", "|N^T M (q_p - q)| at the end [kg m^2]")(out, ref, c),
                                 osclab.expect.near(out.result.final_q, ref.result.final_q, 1e-3, "final q [rad]"))
      end },
    { name = "the tip follows the closed form while the posture settles", experiment = "set_point", points = 2,
      tolerance = CLOSED_FORM, message = "each axis should follow e(0) (1 + wn t) exp(-wn t)",
      check = function(out, _, c)
        local ok, detail = osclab.expect.completed(out.result)
        if not ok then return false, detail end
        return osclab.expect.at_most(out.closed_form, c.tolerance,
          string.format("largest |e_i - e_i,closed form| / |e(0)| (t = %.3f s)", out.closed_form_t))
      end },
    { name = "set point elsewhere with other gains (hidden)", experiment = "set_point", points = 1,
      visibility = "hidden", tolerance = CLOSED_FORM,
      params = { q0 = { 1.0, -1.2, 0.5 }, target = { 0.5, -0.4 }, kp = 225, kv = 30, posture = { 0.0, -1.0, 0.8 } },
      message = "the closed form with Kp = 225, Kv = 30, another target and posture",
      check = function(out, _, c)
        local ok, detail = osclab.expect.completed(out.result)
        if not ok then return false, detail end
        return osclab.expect.at_most(out.closed_form, c.tolerance, "largest |e_i - e_i,closed form| / |e(0)|")
      end },
    { name = "the circle is tracked with posture control", experiment = "circle", points = 1, tolerance = 1e-3,
      message = "after the first half second the tip should stay within 1 mm of the circle",
      check = completed_and("tracking", "largest tip error after 0.5 s [m]") },
    { name = "another circle, another posture (hidden)", experiment = "circle", points = 1, visibility = "hidden",
      tolerance = 1e-3, params = { centre = { 0.4, 1.2 }, radius = 0.25, period = 1.5, phi = 1.8,
                                   posture = "start" },
      message = "the tip should track another circle with another posture",
      check = completed_and("tracking", "largest tip error after 0.5 s [m]") },
  },

  summary = function(o)
    local lines = {}
    local h = o.posture_hold
    if h and h.tip_motion then
      lines[#lines + 1] = string.format("Posture with the tip held: joints moved up to %.3f rad; the tip moved %.2e m "
        .. "(dynamically consistent) against %.2e m (pseudo-inverse projector)", h.joint_motion, h.tip_motion, h.pinv_tip_motion)
      lines[#lines + 1] = string.format("  |N^T M (q_p - q)| at rest: %.2e", h.residual)
    end
    local c = o.circle
    if c and c.tracking then
      lines[#lines + 1] = string.format("Circle: tip error after 0.5 s %.2e m with posture control, %.2e m without; "
        .. "q3 ranges over %.3f rad with, %.3f rad without", c.tracking, c.free_tracking, c.q3_range, c.free_q3_range)
    end
    return kit.plot_notes(o, lines)   -- and a note for each experiment whose plots were skipped
  end,
}
