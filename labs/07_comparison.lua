-- Lab 07: the whole family on the same tasks under the same conditions (after Nakanishi et al.,
-- "Operational Space Control: A Theoretical and Empirical Comparison", IJRR 2008).
-- Handout: docs/labs/07_comparison.md
--
-- Every experiment is one (task, condition) pair and runs all six controllers; the student's
-- Cartesian computed torque is the sixth and is checked against the built-in one's run of the same
-- experiment. The student also predicts the steady-state error of each law under a mass error
-- (theory.md's formulas); the prediction is checked against what the built-in controllers do.

local L1, L2 = 1.0, 1.0
local arm = osclab.two_link_arm{ l1 = L1, l2 = L2 }
-- Every run is a closed loop sampled at 100 Hz or 1 kHz: the fixed-step Runge-Kutta-Nystrom integrator
-- (internal step 1 ms) agrees with the error-controlled default to 1e-8 there and is faster
-- (docs/performance.md).
local INTEGRATOR = "runge_kutta_nystrom4"
local kit = osclab.labkit   -- the lab helper library (docs/authoring.md)
local model_at, copy, draw = kit.model_at, kit.merge, kit.draw
local function ik(x) return kit.two_link_ik(x, L1, L2, "up") end   -- elbow up (q2 < 0)

local JOINT = { kp = 100, kv = 20 }                            -- theory.md's joint CT values
local JT = { stiffness = 400, damping = 40, joint_damping = 0.5 }
local CCT = { kp = 150, kv = 2 * math.sqrt(150) }

--- J(q) of the two-link arm (theory.md's closed form: the lab's IK helpers need it per sample).
local function jacobian(q)
  local s1, c1, s12, c12 = math.sin(q[1]), math.cos(q[1]), math.sin(q[1] + q[2]), math.cos(q[1] + q[2])
  return mat{ { -L1 * s1 - L2 * s12, -L2 * s12 }, { L1 * c1 + L2 * c12, L2 * c12 } }
end


--- The controllers' model: every link's mass and inertia scaled by p.mass_scale[i].
local function model_of(p)
  if p.mass_scale[1] == 1 and p.mass_scale[2] == 1 then return arm end
  return arm:with{ links = {
    { link = 1, mass_scale = p.mass_scale[1], inertia_scale = p.mass_scale[1] },
    { link = 2, mass_scale = p.mass_scale[2], inertia_scale = p.mass_scale[2] } } }
end

--- The task's trajectory and the initial state (at rest, or on the circle at its speed).
local function task_of(p)
  if p.task == "set_point" then
    return osclab.set_point{ x = vec(p.target) }, vec(p.q0), vec{ 0, 0 }
  elseif p.task == "line" then
    return osclab.straight_line{ from = vec(p.from), to = vec(p.to), duration = p.move_time }, ik(p.from), vec{ 0, 0 }
  end
  local traj = osclab.circle{ centre = vec(p.centre), radius = p.radius, period = p.period }
  local x0, xd0 = traj:at(0)
  local q0 = ik(x0)
  return traj, q0, jacobian(q0):solve(xd0)
end

--- Joint PD + g on q_d = IK(x_d), qd_d = J(q_d)^-1 xd_d (section 3 without the feedforward).
local function joint_pd_controller()
  return function(ctx)
    local q_d = ik(ctx.x_d)
    local qd_d = jacobian(q_d):solve(ctx.xd_d)
    return JOINT.kp * (q_d - ctx.q) + JOINT.kv * (qd_d - ctx.qd) + ctx.g
  end
end

local BUILTIN = {
  { key = "joint_pd", label = "joint PD + g", make = joint_pd_controller },
  { key = "joint_computed_torque", label = "joint computed torque (exact IK)", make = function()
      return osclab.joint_space_ik{ kp = JOINT.kp, kv = JOINT.kv, elbow_up = true, acceleration = "analytic" } end },
  { key = "joint_space_ik", label = "joint-space IK (differenced)", make = function()
      return osclab.joint_space_ik{ kp = JOINT.kp, kv = JOINT.kv, elbow_up = true, acceleration = "numerical_difference" } end },
  { key = "inverse_jacobian", label = "inverse Jacobian", make = function()
      return osclab.inverse_jacobian{ kp = JOINT.kp, kv = JOINT.kv, gravity_compensation = true } end },
  { key = "jacobian_transpose", label = "Jacobian transpose + g", make = function()
      return osclab.jacobian_transpose{ stiffness = JT.stiffness, damping = JT.damping,
                                        joint_damping = JT.joint_damping, gravity_compensation = true } end },
  { key = "cartesian_computed_torque", label = "Cartesian CT (built-in)", make = function(p)
      return osclab.cartesian_computed_torque{ kp = p.cct_kp, kv = p.cct_kv } end },
}

local function simulate(p, controller, label, gains)
  local traj, q0, qd0 = task_of(p)
  return osclab.simulate{
    plant = arm, model = model_of(p), controller = controller, gains = gains, label = label,
    trajectory = traj, q0 = q0, qd0 = qd0, duration = p.duration, rate = p.rate,
    torque_limit = p.torque_limit, integrator = INTEGRATOR,
  }
end

local function metrics(r)
  return { label = r.label, status = r.status, rms = r.rms_error, max = r.max_error, final = r.final_error,
           peak_torque = r.peak_torque, saturated = r.saturated_samples }
end

--- One (task, condition): the five built-in laws, the built-in Cartesian CT, and the student's.
local function compare(student, p, run)
  local skipped = {}                   -- why plots could not be drawn, if they could not
  local rows, results = {}, {}
  for i, c in ipairs(BUILTIN) do
    -- While grading only the built-in Cartesian CT is needed (the checks compare against it);
    -- the other five rows are for the practice run's table and plots.
    if run.grading and i < #BUILTIN then goto next end
    local r = simulate(p, c.make(p), c.label)
    rows[#rows + 1] = metrics(r)
    results[#results + 1] = r
    ::next::
  end
  local builtin = results[#results]
  local mine = simulate(p, student.cartesian_computed_torque, "Cartesian CT (yours)",
                        { kp = vec{ p.cct_kp, p.cct_kp }, kv = vec{ p.cct_kv, p.cct_kv } })
  rows[#rows + 1] = metrics(mine)
  -- The student's run against the built-in one, sample by sample.
  local a, b = mine:channel("x"), builtin:channel("x")
  local gap = (#a == #b) and 0 or math.huge
  for k = 1, math.min(#a, #b) do
    gap = math.max(gap, math.abs(a[k][1] - b[k][1]), math.abs(a[k][2] - b[k][2]))
  end
  skipped[#skipped + 1] = draw(run, function()
    local all = { table.unpack(results, 1, 5) }
    all[#all + 1] = mine
    osclab.plot{ results = all, channel = "e", title = p.title .. ": task error x_d - x [m]",
                 file = run.name .. "_error.png" }
    osclab.plot{ results = all, channel = "tau", title = p.title .. ": applied torques [N m]",
                 file = run.name .. "_tau.png" }
    if p.condition == "nominal" then
      osclab.plot_xy{ results = all, target = p.target and vec(p.target) or nil, snapshots = 0,
                      title = p.title .. ": the six tip paths", file = p.task .. "_xy.png" }
    end
  end)
  return { plots_skipped = skipped[1], result = mine, rows = rows, gap = gap, title = p.title }
end

--- The set point with a mass error: each built-in law's steady-state error against the
--- student's prediction from the final pose.
local function steady_state(student, p, _)
  local model = model_of(p)
  local cases = {}
  for _, c in ipairs(BUILTIN) do
    local r = simulate(p, c.make(p), c.label)
    local q = r.final_q
    local believed = model_at(model, q)
    local truth = model_at(arm, q)
    local data = { J = truth.J, Mhat = believed.M, dg = truth.g - believed.g,
                   kp = c.key == "jacobian_transpose" and vec{ JT.stiffness, JT.stiffness }
                        or c.key == "cartesian_computed_torque" and vec{ p.cct_kp, p.cct_kp }
                        or vec{ JOINT.kp, JOINT.kp } }
    local joint_space = c.key == "joint_pd" or c.key == "joint_computed_torque" or c.key == "joint_space_ik"
    local measured
    if joint_space then    -- q_d - q, wrapped: the controllers' IK may differ from ours by 2 pi
      local e = ik(vec(p.target)) - q
      measured = vec{ math.atan(math.sin(e[1]), math.cos(e[1])), math.atan(math.sin(e[2]), math.cos(e[2])) }
    else
      measured = vec(p.target) - truth.x
    end
    local predicted = student.predicted_steady_state_error(c.key, data)
    -- The same balance with unequal gains per axis (the runs' are equal): an index slip
    -- (kp[1] for kp[2]) shows only here. Judged against the reference's prediction.
    local unequal = { J = data.J, Mhat = data.Mhat, dg = data.dg, kp = data.kp:cmul(vec{ 1.5, 0.5 }) }
    cases[c.key] = { measured = measured, predicted = predicted, label = c.label,
                     unequal_gains = student.predicted_steady_state_error(c.key, unequal),
                     residual_speed = r.final_qd:norm(), status = r.status }
  end
  return { cases = cases }
end

-- ---- Tasks and conditions ---------------------------------------------------------------------

local TASKS = {
  set_point = { task = "set_point", q0 = { 1.5, -1.2 }, target = { 1.3, 0.9 }, duration = 3.0,
                label = "set point" },
  line = { task = "line", from = { 0.9, 0.5 }, to = { 1.72, 0.96 }, move_time = 0.8, duration = 1.8,
           label = "line to 1.97 m" },
  circle = { task = "circle", centre = { 1.0, 0.6 }, radius = 0.4, period = 1.2, duration = 2.4,
             label = "circle" },
}
local CONDITIONS = {
  nominal = { mass_scale = { 1, 1 }, rate = 1000, torque_limit = math.huge, label = "nominal" },
  mass_error = { mass_scale = { 0.8, 0.8 }, rate = 1000, torque_limit = math.huge, label = "20% mass error" },
  rate_100hz = { mass_scale = { 1, 1 }, rate = 100, torque_limit = math.huge, label = "100 Hz" },
  torque_limit = { mass_scale = { 1, 1 }, rate = 1000, torque_limit = 25, label = "25 N m limit" },
}
local TASK_ORDER = { "set_point", "line", "circle" }
local CONDITION_ORDER = { "nominal", "mass_error", "rate_100hz", "torque_limit" }

local experiments = {}
for _, t in ipairs(TASK_ORDER) do
  for _, c in ipairs(CONDITION_ORDER) do
    local p = copy(TASKS[t], CONDITIONS[c])
    p.condition, p.cct_kp, p.cct_kv = c, CCT.kp, CCT.kv
    p.title = TASKS[t].label .. ", " .. CONDITIONS[c].label
    p.label = nil
    experiments[#experiments + 1] = { name = t .. "_" .. c, controller = "Cartesian CT (yours)",
      task = p.title, uses = { "cartesian_computed_torque" }, params = p, run = compare }
  end
end
experiments[#experiments + 1] = { name = "steady_state", controller = "the five built-in laws",
  task = "set point, 20% mass error", uses = { "predicted_steady_state_error" },
  params = copy(TASKS.set_point, copy(CONDITIONS.mass_error, { duration = 5.0, label = "steady state",
                                                              cct_kp = CCT.kp, cct_kv = CCT.kv })),
  run = steady_state }

-- ---- Checks ----------------------------------------------------------------------------------

-- Same law, same model, same plant: only round-off separates the two runs (the integrator's
-- error control sees the same torques to ~1e-15), so 1e-6 m is loose for a right law and tight
-- for a wrong one (a missing term moves the tip by millimetres).
local MATCH = 1e-6
local function match_check(out, _, c)
  local ok, detail = osclab.expect.completed(out.result)
  if not ok then return false, detail end
  return osclab.expect.at_most(out.gap, c.tolerance, "largest |x_yours - x_built-in| [m] (" .. out.title .. ")")
end

local checks = {}
for _, m in ipairs{ { "set_point_nominal", "set point" }, { "line_nominal", "line into the near-singular region" },
                    { "circle_nominal", "circle" }, { "set_point_mass_error", "set point with 20% mass error" },
                    { "circle_rate_100hz", "circle at 100 Hz" }, { "line_torque_limit", "line with the 25 N m limit" } } do
  checks[#checks + 1] = { name = "your Cartesian CT matches the built-in: " .. m[2], experiment = m[1], points = 1,
    tolerance = MATCH, message = "your controller's run should match the built-in Cartesian computed torque's",
    check = match_check }
end
checks[#checks + 1] = { name = "your Cartesian CT with other gains and model error (hidden)",
  experiment = "set_point_mass_error", points = 1, visibility = "hidden", tolerance = MATCH,
  params = { q0 = { -0.2, 1.6 }, target = { 0.4, 1.4 }, mass_scale = { 1.25, 0.75 }, cct_kp = 200,
             cct_kv = 2 * math.sqrt(200) },
  message = "with Kp = 200 and a mixed mass error your run should still match the built-in's",
  check = match_check }

-- The balances at rest are exact at the final pose (they hold for any q where qd = 0), so the
-- prediction matches the run to its residual motion after 5 s (< 1e-8): 1 % plus 1e-7 is room
-- for that, far tighter than any wrong formula (they are off by 10 % to 100 %).
local function prediction_check(key)
  return function(out, _, c)
    local case = out.cases[key]
    local tol = c.tolerance * case.measured:norm() + 1e-7
    return osclab.expect.near(case.predicted, case.measured, tol, "steady-state error of " .. case.label)
  end
end
for _, k in ipairs{ "joint_pd", "joint_computed_torque", "joint_space_ik", "inverse_jacobian",
                    "jacobian_transpose", "cartesian_computed_torque" } do
  checks[#checks + 1] = { name = "predicted steady-state error: " .. k, experiment = "steady_state", points = 1,
    tolerance = 0.01, message = "theory's balance at rest should predict the measured error", check = prediction_check(k) }
end
checks[#checks + 1] = { name = "predicted steady-state errors elsewhere (hidden)", experiment = "steady_state",
  points = 2, visibility = "hidden", tolerance = 0.01,
  params = { q0 = { 1.2, -1.0 }, target = { -0.6, 1.3 }, mass_scale = { 1.3, 0.7 } },
  message = "the predictions should hold for another target and a mixed mass error, and with unequal gains per axis",
  check = function(out, ref, c)
    local all_ok, wrong = true, {}
    for _, k in ipairs{ "joint_pd", "joint_computed_torque", "joint_space_ik", "inverse_jacobian",
                        "jacobian_transpose", "cartesian_computed_torque" } do
      local ok, detail = prediction_check(k)(out, ref, c)
      if not ok then all_ok, wrong[#wrong + 1] = false, detail or k end
      local seen, expected = out.cases[k].unequal_gains, ref.cases[k].unequal_gains
      ok, detail = osclab.expect.near(seen, expected, 1e-9 * expected:norm() + 1e-12,
                                      "prediction of " .. out.cases[k].label .. " with Kp scaled by (1.5, 0.5)")
      if not ok then all_ok, wrong[#wrong + 1] = false, detail end
    end
    return all_ok, all_ok and "all six predictions hold, with equal and unequal gains" or table.concat(wrong, "; ")
  end }

return osclab.lab{
  id       = "07_comparison",
  title    = "Lab 07: the family compared (set point, near-singular line, circle; model error, 100 Hz, torque limit)",
  handout  = "../docs/labs/07_comparison.md",
  starter  = "../starters/07_comparison.lua",
  solution = "../solutions/07_comparison.lua",
  limits   = { seconds = 180 },

  functions = {
    { name = "cartesian_computed_torque", result = "vector", receives = "ctx: J, M, Cqd, g, Jdqd, Lambda, x, xdot, x_d, xd_d, xdd_d, gains",
      returns = "tau (2)", points = 7 },
    { name = "predicted_steady_state_error", result = "vector", receives = "controller name, { J, Mhat, dg, kp }",
      returns = "error vector (2): joint for joint laws, task otherwise", points = 8 },
  },
  experiments = experiments,
  checks = checks,

  summary = function(o)
    local lines = { "The family, every task and condition (errors in m; peak torque in N m):",
      string.format("  %-30s %-34s %10s %10s %10s %8s %6s %s", "task, condition", "controller", "rms", "max",
                    "final", "peak tau", "sat.", "status") }
    local csv = {}
    for _, t in ipairs(TASK_ORDER) do
      for _, c in ipairs(CONDITION_ORDER) do
        local out = o[t .. "_" .. c]
        if out and out.rows then
          for _, r in ipairs(out.rows) do
            lines[#lines + 1] = string.format("  %-30s %-34s %10.2e %10.2e %10.2e %8.1f %6d %s", out.title, r.label,
              r.rms, r.max, r.final, r.peak_torque, r.saturated, r.status)
          end
        end
      end
    end
    local ss = o.steady_state
    if ss and ss.cases then
      lines[#lines + 1] = ""
      lines[#lines + 1] = "Steady state with the 20% mass error: measured against your prediction"
      for _, k in ipairs{ "joint_pd", "joint_computed_torque", "joint_space_ik", "inverse_jacobian",
                          "jacobian_transpose", "cartesian_computed_torque" } do
        local case = ss.cases[k]
        lines[#lines + 1] = string.format("  %-34s measured (%10.3e, %10.3e)   predicted (%10.3e, %10.3e)",
          case.label, case.measured[1], case.measured[2], case.predicted[1], case.predicted[2])
      end
    end
    return kit.plot_notes(o, lines)   -- and a note for each experiment whose plots were skipped
  end,
}
