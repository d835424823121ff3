-- Lab 01: alpha-beta partitioning on the nonlinear spring-mass-damper of the lecture notes,
-- section 1:  m xdd + b xd + q x^3 = f,  f = alpha f' + beta.  Handout: docs/labs/01_alpha_beta.md
--
-- The student writes alpha_beta(ctx). Its model (m_hat, b_hat, q_hat) arrives in ctx.gains, so the
-- lab can hand it wrong models; the controller's osclab model is set to the same numbers.
-- Checks compare against theory (theory.md): the closed-form error of e'' + kv e' + kp e = 0 and
-- the steady-state error m_hat kp e = (q - q_hat) x^3 of a wrong model.

-- The plant (the truth): 2 kg, 2 N s/m, 50 N/m^3 (50 N at 1 m, 0.05 N at 0.1 m).
local PLANT = { mass = 2.0, damping = 2.0, stiffness = 50.0 }
local plant = osclab.spring_mass_damper(PLANT)

local RATE = 1000      -- control rate [Hz]

-- ---- Theory ------------------------------------------------------------------------------------

--- e(t) of e'' + kv e' + kp e = 0 from e(0) = e0, e'(0) = ed0, for any kp > 0, kv >= 0
--- (critically damped: (e0 + (ed0 + wn e0) t) exp(-wn t)).
local function closed_form_error(t, e0, ed0, kp, kv)
  local disc = kv * kv - 4 * kp
  if math.abs(disc) < 1e-9 * kp then
    local wn = math.sqrt(kp)
    return (e0 + (ed0 + wn * e0) * t) * math.exp(-wn * t)
  elseif disc > 0 then
    local r = math.sqrt(disc)
    local r1, r2 = (-kv + r) / 2, (-kv - r) / 2
    local a = (ed0 - r2 * e0) / (r1 - r2)
    return a * math.exp(r1 * t) + (e0 - a) * math.exp(r2 * t)
  else
    local sigma, wd = -kv / 2, math.sqrt(-disc) / 2
    return math.exp(sigma * t) * (e0 * math.cos(wd * t) + (ed0 - sigma * e0) / wd * math.sin(wd * t))
  end
end

--- The steady-state error of a wrong model at the set point x_d: at rest the plant needs q x^3 and
--- the controller gives m_hat kp e + q_hat x^3, so m_hat kp e = (q - q_hat) x^3 with x = x_d - e.
--- Solved by Newton's method (the left side grows, the right side is monotone in e: one root).
local function steady_state_error(x_d, kp, model)
  local dq = PLANT.stiffness - model.q
  local e = 0
  for _ = 1, 60 do
    local x = x_d - e
    local r = model.m * kp * e - dq * x ^ 3
    local dr = model.m * kp + 3 * dq * x ^ 2
    local step = r / dr
    e = e - step
    if math.abs(step) < 1e-15 then break end
  end
  return e
end

-- ---- One run ---------------------------------------------------------------------------------

--- Simulates the student's alpha_beta on the plant with model `model` = {m, b, q}.
local function run_alpha_beta(student, p, model, trajectory, label)
  return osclab.simulate{
    plant      = plant,
    model      = plant:with{ mass = model.m, damping = model.b, stiffness = model.q },
    controller = student.alpha_beta,
    gains      = { kp = p.kp, kv = p.kv, m = model.m, b = model.b, q = model.q },
    trajectory = trajectory,
    q0         = vec{ p.x0 },
    duration   = p.duration,
    rate       = RATE,
    label      = label,
  }
end

local function exact_model() return { m = PLANT.mass, b = PLANT.damping, q = PLANT.stiffness } end

--- Largest |e(t_k) - e_closed_form(t_k)| over the recorded samples.
local function deviation_from_closed_form(res, e0, kp, kv)
  local t, e = res:channel("t"), res:channel("e")
  local worst, worst_t = 0, 0
  for k = 1, #t do
    local d = math.abs(e[k] - closed_form_error(t[k], e0, 0, kp, kv))
    if d > worst then worst, worst_t = d, t[k] end
  end
  return worst, worst_t
end

-- ---- Experiments -----------------------------------------------------------------------------

local function perfect_model(student, p, run)
  local res = run_alpha_beta(student, p, exact_model(), osclab.set_point{ q = vec{ p.target } }, "alpha-beta, exact model")
  local e0 = p.target - p.x0
  local dev, at = deviation_from_closed_form(res, e0, p.kp, p.kv)
  if run.plots then
    res:plot{ "q", "q_d", title = "Step with the exact model: x and x_d", file = run.name .. ".png" }
    res:csv(run.name .. ".csv")
  end
  return { result = res, deviation = dev, deviation_time = at, e0 = e0 }
end

local function tracking(student, p, run)
  local traj = osclab.quintic{ from = vec{ p.x0 }, to = vec{ p.target }, duration = p.move_time }
  local res = run_alpha_beta(student, p, exact_model(), traj, "alpha-beta, exact model")
  if run.plots then
    res:plot{ "q", "q_d", title = "Quintic move with the exact model", file = run.name .. ".png" }
    res:plot{ "e", title = "Tracking error x_d - x", file = run.name .. "_error.png" }
    res:csv(run.name .. ".csv")
  end
  return { result = res }
end

local function wrong_models(student, p, run)
  local spring_model = { m = PLANT.mass * p.mass_scale_s, b = PLANT.damping * p.damping_scale_s,
                         q = PLANT.stiffness * p.stiffness_scale_s }
  local mass_model = { m = PLANT.mass * p.mass_scale_m, b = PLANT.damping, q = PLANT.stiffness }
  local step = osclab.set_point{ q = vec{ p.target } }
  local spring = run_alpha_beta(student, p, spring_model, step, "wrong spring")
  local mass = run_alpha_beta(student, p, mass_model, step, "wrong mass")
  local exact = run_alpha_beta(student, p, exact_model(), step, "exact model")
  if run.plots then
    osclab.plot{ results = { exact, spring, mass }, channels = { "q", "q_d" },
                 title = "Step with wrong models: x", file = run.name .. ".png" }
    spring:csv(run.name .. "_spring.csv")
    mass:csv(run.name .. "_mass.csv")
  end
  return {
    result = spring,
    spring_error = p.target - spring.final_q[1],
    spring_predicted = steady_state_error(p.target, p.kp, spring_model),
    mass_error = p.target - mass.final_q[1],
    spring_summary = spring, mass_summary = mass,
  }
end

local function gain_sweep(student, p, run)
  local model = { m = PLANT.mass, b = PLANT.damping, q = PLANT.stiffness * p.stiffness_scale_s }
  local out = { errors = {}, predicted = {}, kps = p.kps, runs = {}, target = p.target, m_hat = model.m }
  local results = {}
  for i, kp in ipairs(p.kps) do
    local pk = { kp = kp, kv = 2 * math.sqrt(kp), x0 = p.x0, duration = p.duration }
    local res = run_alpha_beta(student, pk, model, osclab.set_point{ q = vec{ p.target } },
                               string.format("kp = %g", kp))
    results[i] = res
    out.errors[i] = p.target - res.final_q[1]
    out.predicted[i] = steady_state_error(p.target, kp, model)
    out.runs[i] = res
  end
  out.result = results[#results]
  if run.plots then
    osclab.plot{ results = results, channels = { "q", "q_d" }, title = "Wrong spring, rising gains: x",
                 file = run.name .. ".png" }
  end
  return out
end

-- ---- Checks' helpers -------------------------------------------------------------------------

local function closed_form_check(out, _, c)
  local ok, detail = osclab.expect.completed(out.result)
  if not ok then return false, detail end
  -- Relative to the step: the zero-order hold lags the continuous law by half a sample, which at
  -- wn = 8..10 rad/s and 1 kHz shifts the error by about wn T / 2 * e0 / e ~ 0.2 % of the step;
  -- dropping beta's damper term (b xd / m ~ 1.5 m/s^2) already shows as 2.6 %.
  return osclab.expect.at_most(out.deviation / math.abs(out.e0), c.tolerance,
    string.format("largest |e - e_closed_form| / |e0| (worst at t = %.3f s)", out.deviation_time))
end

local function wrong_spring_check(out, _, c)
  return osclab.expect.near(out.spring_error, out.spring_predicted, c.tolerance,
                            "steady-state error x_d - x [m] with the wrong spring")
end

local VISIBLE = { x0 = 0.0, target = 1.0, kp = 64, kv = 16, duration = 3.0 }

local function params(extra) return osclab.labkit.merge(VISIBLE, extra) end

return osclab.lab{
  id       = "01_alpha_beta",
  title    = "Lab 01: alpha-beta partitioning on a nonlinear spring",
  handout  = "../docs/labs/01_alpha_beta.md",
  starter  = "../starters/01_alpha_beta.lua",
  solution = "../solutions/01_alpha_beta.lua",

  functions = {
    { name = "alpha_beta", result = "vector", receives = "ctx: x = ctx.q[1], xd = ctx.qd[1], x_d, xd_d, xdd_d; gains kp, kv, m, b, q (the model)",
      returns = "f: the force, a vector of 1 [N]", points = 10 },
  },

  experiments = {
    { name = "perfect_model", controller = "alpha-beta", task = "step 0 -> 1 m, exact model",
      uses = { "alpha_beta" }, params = params(), run = perfect_model },
    { name = "tracking", controller = "alpha-beta", task = "quintic 0 -> 1 m in 1 s",
      uses = { "alpha_beta" }, params = params{ move_time = 1.0, duration = 2.0 }, run = tracking },
    { name = "wrong_models", controller = "alpha-beta", task = "step, q_hat = q/2 | m_hat = 1.5 m",
      uses = { "alpha_beta" },
      params = params{ duration = 4.0, mass_scale_s = 1.0, damping_scale_s = 1.0, stiffness_scale_s = 0.5,
                       mass_scale_m = 1.5 },
      run = wrong_models },
    { name = "gain_sweep", controller = "alpha-beta", task = "step, q_hat = q/2, kp = 16, 64, 256",
      uses = { "alpha_beta" },
      params = params{ duration = 4.0, stiffness_scale_s = 0.5, kps = { 16, 64, 256 } }, run = gain_sweep },
  },

  checks = {
    { name = "exact model: the error follows e'' + kv e' + kp e = 0", experiment = "perfect_model",
      points = 2, tolerance = 0.01,
      message = "with the exact model the error should follow the closed form (e0 + wn e0 t) exp(-wn t) within 1 % of the step",
      check = closed_form_check },
    { name = "exact model: closed form for another step and other gains", experiment = "perfect_model",
      points = 1, visibility = "hidden", tolerance = 0.01,
      params = { x0 = 0.4, target = -0.7, kp = 144, kv = 24 },
      message = "with the exact model the error should follow the closed form within 1 % of the step",
      check = closed_form_check },
    { name = "exact model: tracks the quintic move", experiment = "tracking", points = 2,
      -- About two samples of travel at the peak speed 1.875 m/s (1 kHz): the hold's lag is half
      -- a sample; leaving out xdd_d costs ~6 cm, leaving out beta's damper ~2 cm.
      tolerance = 2e-3,
      message = "with the exact model and the feed-forward xdd_d, |x_d - x| should stay below 2 mm",
      check = function(out, _, c)
        return osclab.expect.all({ osclab.expect.completed(out.result) },
          { osclab.expect.at_most(out.result.max_error, c.tolerance, "max |x_d - x| [m]") })
      end },
    { name = "wrong spring: steady-state error m_hat kp e = (q - q_hat) x^3", experiment = "wrong_models",
      points = 2,
      -- The run ends 4 s = 32 / wn after the step: the transient is below 1e-12; what remains is
      -- the integrator's accuracy (1e-8 relative).
      tolerance = 1e-5,
      message = "with q_hat = q/2 the mass should settle short of the target by the predicted error",
      check = wrong_spring_check },
    { name = "wrong mass: no steady-state error", experiment = "wrong_models", points = 1,
      tolerance = 1e-5,
      message = "a wrong m_hat multiplies f', which is zero at rest: the error should settle to zero",
      check = function(out, _, c)
        return osclab.expect.at_most(math.abs(out.mass_error), c.tolerance, "|x_d - x| at the end [m]")
      end },
    { name = "wrong spring and damper: steady-state error elsewhere", experiment = "wrong_models",
      points = 1, visibility = "hidden", tolerance = 1e-5,
      params = { target = 0.8, x0 = -0.2, kp = 81, kv = 18, stiffness_scale_s = 1.4, damping_scale_s = 0.5,
                 mass_scale_s = 0.8, mass_scale_m = 0.7 },
      message = "with q_hat = 1.4 q the mass should stop beyond the target by the predicted error",
      check = wrong_spring_check },
    { name = "big enough gains: the error falls like 1/kp", experiment = "gain_sweep", points = 1,
      tolerance = 1e-5,
      message = "each gain's steady-state error should match m_hat kp e = (q - q_hat) x^3",
      check = function(out, _, c)
        local expectations = {}
        for i, kp in ipairs(out.kps) do
          expectations[i] = { osclab.expect.near(out.errors[i], out.predicted[i], c.tolerance,
                                                 string.format("steady-state error at kp = %g [m]", kp)) }
        end
        return osclab.expect.all(table.unpack(expectations))
      end },
  },

  summary = function(outcomes)
    local lines = {}
    local sweep = outcomes.gain_sweep
    if sweep and sweep.errors then
      lines[#lines + 1] = "Wrong spring (q_hat = q/2): steady-state error against kp"
      for i, kp in ipairs(sweep.kps) do
        -- m_hat kp e / x^3 recovers q - q_hat = 25 N/m^3 whatever the gain: e falls like 1/kp.
        local x = sweep.target - sweep.errors[i]
        lines[#lines + 1] = string.format("  kp = %5g   e = %.5f m   predicted %.5f m   m_hat kp e / x^3 = %.3f N/m^3",
          kp, sweep.errors[i], sweep.predicted[i], sweep.m_hat * kp * sweep.errors[i] / x ^ 3)
      end
    end
    return lines
  end,
}
