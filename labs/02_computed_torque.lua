-- Lab 02: joint computed torque on the two-link arm (lecture notes, eq. 2 and 3).
-- Handout: docs/labs/02_computed_torque.md
--
-- The student writes computed_torque(ctx) from the model's M, C qd and g in ctx. Checks compare
-- against theory (shared/notes/theory.md), evaluated here from the two-link closed forms, not
-- from the engine: each joint's closed-form error of e'' + Kv e' + Kp e = 0, and the
-- steady-state error e = Kp^-1 M_hat^-1 (g - g_hat) of a wrong model.

local L1, L2, M1, M2 = 1.0, 1.0, 1.0, 1.0
local G = 9.81
local arm = osclab.two_link_arm{ l1 = L1, l2 = L2, m1 = M1, m2 = M2 }
local RATE = 1000

-- ---- Theory: the two-link closed forms (uniform rods: lc = l/2, I = m l^2 / 12) ------------

--- M(q) of the two-link arm for link masses m1, m2 (and inertias i1, i2 about the centres).
local function mass_matrix(q, m1, m2, i1, i2)
  local lc1, lc2 = L1 / 2, L2 / 2
  local c2 = math.cos(q[2])
  local m11 = m1 * lc1 ^ 2 + i1 + m2 * (L1 ^ 2 + lc2 ^ 2 + 2 * L1 * lc2 * c2) + i2
  local m12 = m2 * (lc2 ^ 2 + L1 * lc2 * c2) + i2
  local m22 = m2 * lc2 ^ 2 + i2
  return mat{ { m11, m12 }, { m12, m22 } }
end

--- g(q) for rods of masses m1, m2 and a point payload mp at the tip.
local function gravity(q, m1, m2, mp)
  local lc1, lc2 = L1 / 2, L2 / 2
  local c1, c12 = math.cos(q[1]), math.cos(q[1] + q[2])
  return vec{ (m1 * lc1 + m2 * L1) * G * c1 + m2 * lc2 * G * c12 + mp * G * (L1 * c1 + L2 * c12),
              m2 * lc2 * G * c12 + mp * G * L2 * c12 }
end

--- Critically damped error of one joint: (e0 + wn e0 t) exp(-wn t), from rest.
local function closed_form_error(t, e0, wn)
  return (e0 + wn * e0 * t) * math.exp(-wn * t)
end

-- ---- Runs ------------------------------------------------------------------------------------

--- The plant and model of a run: the model's forearm mass (and inertia) scaled by
--- p.forearm_scale; the plant carries p.payload [kg] the model does not know of.
local function plant_and_model(p)
  local plant = arm
  if p.payload > 0 then plant = arm:with{ payload = p.payload } end
  local model = arm
  if p.forearm_scale ~= 1 then
    model = arm:with{ link = 2, mass_scale = p.forearm_scale, inertia_scale = p.forearm_scale }
  end
  return plant, model
end

local function run_ct(student, p, trajectory, label)
  local plant, model = plant_and_model(p)
  return osclab.simulate{
    plant = plant, model = model,
    controller = student.computed_torque,
    gains = { kp = vec(p.kp), kv = vec(p.kv) },
    trajectory = trajectory,
    q0 = vec(p.q0),
    duration = p.duration, rate = RATE, label = label,
  }
end

local function set_point(student, p, run)
  local res = run_ct(student, p, osclab.set_point{ q = vec(p.target) }, "computed torque")
  -- Largest deviation of each joint's error from its own closed form, relative to its step.
  local t, e = res:channel("t"), res:channel("e")
  local worst, worst_joint, worst_t = 0, 1, 0
  for i = 1, 2 do
    local e0, wn = p.target[i] - p.q0[i], math.sqrt(p.kp[i])
    for k = 1, #t do
      local d = math.abs(e[k][i] - closed_form_error(t[k], e0, wn)) / math.abs(e0)
      if d > worst then worst, worst_joint, worst_t = d, i, t[k] end
    end
  end
  if run.plots then
    res:plot{ "q", "q_d", title = "Set point with the exact model: q and q_d", file = run.name .. "_q.png" }
    res:plot{ "e", title = "Joint errors q_d - q (each follows its own closed form)", file = run.name .. "_error.png" }
    res:plot_xy{ title = "Set point: the tip's path (joint-space motion is curved in Cartesian space)",
                 file = run.name .. "_xy.png" }
    res:csv(run.name .. ".csv")
  end
  return { result = res, deviation = worst, deviation_joint = worst_joint, deviation_time = worst_t }
end

local function tracking(student, p, run)
  local traj = osclab.quintic{ from = vec(p.q0), to = vec(p.target), duration = p.move_time }
  local res = run_ct(student, p, traj, "computed torque")
  if run.plots then
    res:plot{ "q", "q_d", title = "Quintic joint move: q and q_d", file = run.name .. "_q.png" }
    res:plot{ "e", title = "Tracking error q_d - q", file = run.name .. "_error.png" }
    res:csv(run.name .. ".csv")
  end
  return { result = res }
end

local function model_mismatch(student, p, run)
  local res = run_ct(student, p, osclab.set_point{ q = vec(p.target) }, "computed torque, wrong model")
  local q = res.final_q
  -- e = Kp^-1 M_hat(q)^-1 (g(q) - g_hat(q)) at the pose where the arm stops.
  local s = p.forearm_scale
  local m_hat = mass_matrix(q, M1, M2 * s, M1 * L1 ^ 2 / 12, s * M2 * L2 ^ 2 / 12)
  local dg = gravity(q, M1, M2, p.payload) - gravity(q, M1, M2 * s, 0)
  local predicted = m_hat:inverse() * dg
  predicted = vec{ predicted[1] / p.kp[1], predicted[2] / p.kp[2] }
  if run.plots then
    res:plot{ "e", title = "Wrong model: q_d - q settles at Kp^-1 M_hat^-1 (g - g_hat)", file = run.name .. "_error.png" }
    res:csv(run.name .. ".csv")
  end
  return { result = res, error = vec(p.target) - q, predicted = predicted }
end

-- ---- Parameters ------------------------------------------------------------------------------

local GAINS = { kp = { 100, 64 }, kv = { 20, 16 } }
local function params(extra)
  return osclab.labkit.merge({ kp = GAINS.kp, kv = GAINS.kv, payload = 0, forearm_scale = 1 }, extra)
end

local function closed_form_check(out, _, c)
  local ok, detail = osclab.expect.completed(out.result)
  if not ok then return false, detail end
  return osclab.expect.at_most(out.deviation, c.tolerance,
    string.format("largest |e_i - e_i,closed form| / |e_i(0)| (joint %d, t = %.3f s)",
                  out.deviation_joint, out.deviation_time))
end

local function mismatch_check(out, _, c)
  local ok, detail = osclab.expect.completed(out.result)
  if not ok then return false, detail end
  -- Relative to the predicted error (a few hundredths of a rad) plus the integrator's accuracy.
  local tol = c.tolerance * out.predicted:norm() + 1e-6
  return osclab.expect.near(out.error, out.predicted, tol, "steady-state error q_d - q [rad]")
end

return osclab.lab{
  id       = "02_computed_torque",
  title    = "Lab 02: joint computed torque on the two-link arm",
  handout  = "../docs/labs/02_computed_torque.md",
  starter  = "../starters/02_computed_torque.lua",
  solution = "../solutions/02_computed_torque.lua",

  functions = {
    { name = "computed_torque", result = "vector", receives = "ctx: q, qd, q_d, qd_d, qdd_d, M, Cqd, g, gains.kp, gains.kv",
      returns = "tau: joint torques, vector (2) [N m]", points = 10 },
  },

  experiments = {
    { name = "set_point", controller = "computed torque", task = "joint step, exact model",
      uses = { "computed_torque" },
      params = params{ q0 = { -1.2, 0.4 }, target = { 0.3, 1.3 }, duration = 2.5 }, run = set_point },
    { name = "tracking", controller = "computed torque", task = "quintic (-1, 0.3) -> (1, 2) in 1 s",
      uses = { "computed_torque" },
      params = params{ q0 = { -1.0, 0.3 }, target = { 1.0, 2.0 }, move_time = 1.0, duration = 1.5 },
      run = tracking },
    { name = "model_mismatch", controller = "computed torque", task = "step, forearm -20 %, 0.5 kg payload",
      uses = { "computed_torque" },
      params = params{ q0 = { -1.2, 0.4 }, target = { 0.3, 1.3 }, duration = 4.0, forearm_scale = 0.8,
                       payload = 0.5 },
      run = model_mismatch },
  },

  checks = {
    { name = "exact model: each joint follows its closed form", experiment = "set_point", points = 3,
      -- The zero-order hold lags by half a sample: about wn T / 2 ~ 0.5 % of the step at
      -- wn = 10 rad/s, 1 kHz. Dropping C qd or M, or other gains, costs well over 5 %.
      tolerance = 0.01,
      message = "with the exact model each joint's error should follow (e0 + wn e0 t) exp(-wn t) within 1 % of its step",
      check = closed_form_check },
    { name = "exact model: closed form from another pose with other gains", experiment = "set_point",
      points = 1, visibility = "hidden", tolerance = 0.01,
      params = { q0 = { 0.5, -1.0 }, target = { -0.6, -0.2 }, kp = { 81, 144 }, kv = { 18, 24 } },
      message = "with the exact model each joint's error should follow its closed form within 1 % of its step",
      check = closed_form_check },
    { name = "exact model: tracks a fast quintic move", experiment = "tracking", points = 2,
      -- The hold's half-sample lag at the peak speed 3.75 rad/s is ~2e-3 rad before the servo
      -- corrects it; leaving out C qd (several N m at this speed) costs ~5e-2 rad.
      tolerance = 2e-3,
      message = "with the exact model ||q_d - q|| should stay below 2 mrad during the move",
      check = function(out, _, c)
        return osclab.expect.all({ osclab.expect.completed(out.result) },
          { osclab.expect.at_most(out.result.max_error, c.tolerance, "max ||q_d - q|| [rad]") })
      end },
    { name = "exact model: tracks a move elsewhere", experiment = "tracking", points = 1,
      visibility = "hidden", tolerance = 2e-3,
      params = { q0 = { 1.2, -0.4 }, target = { -0.3, -2.1 }, move_time = 0.9, kp = { 144, 100 }, kv = { 24, 20 } },
      message = "with the exact model ||q_d - q|| should stay below 2 mrad during the move",
      check = function(out, _, c)
        return osclab.expect.all({ osclab.expect.completed(out.result) },
          { osclab.expect.at_most(out.result.max_error, c.tolerance, "max ||q_d - q|| [rad]") })
      end },
    { name = "wrong model: steady-state error Kp^-1 M_hat^-1 (g - g_hat)", experiment = "model_mismatch",
      points = 2, tolerance = 0.01,
      message = "with the wrong model the arm should settle at the error predicted from the model's M and g",
      check = mismatch_check },
    { name = "wrong model elsewhere: steady-state error as predicted", experiment = "model_mismatch",
      points = 1, visibility = "hidden", tolerance = 0.01,
      params = { q0 = { 0.2, 0.3 }, target = { 1.1, -0.8 }, forearm_scale = 1.25, payload = 0,
                 kp = { 64, 81 }, kv = { 16, 18 } },
      message = "with the wrong model the arm should settle at the error predicted from the model's M and g",
      check = mismatch_check },
  },
}
