-- Lab 03: Jacobian transpose control (lecture notes, section 4.2 and example 4.2.1).
-- Handout: docs/labs/03_jacobian_transpose.md
--
-- The student writes jacobian(q, l1, l2) and jacobian_transpose(ctx):
--   F = K (x_d - x) - D xdot,   tau = J^T F - Dq qd [+ g(q)].
-- Checks compare against theory (shared/notes/theory.md), evaluated here from the two-link
-- closed forms: J; at q = (0, 0) tau1 = (l1 + l2) Fy, tau2 = l2 Fy and Fx is ignored; asymptotic
-- stability with gravity compensation (Takegaki-Arimoto); the sag x_d - x = K^-1 J^-T g without it.

local L1, L2 = 1.0, 1.0
local G = 9.81
local arm = osclab.two_link_arm{ l1 = L1, l2 = L2 }                     -- uniform 1 kg rods
local flat_arm = osclab.two_link_arm{ l1 = L1, l2 = L2, gravity = vec{ 0, 0, 0 },
                                      name = "two-link arm on a table" }  -- example 4.2.1: no gravity
local kit = osclab.labkit
local RATE = 1000
-- Every run is a closed loop sampled at 1 kHz: the fixed-step Runge-Kutta-Nystrom integrator
-- (internal step 1 ms) agrees with the error-controlled default to 1e-8 there and is faster
-- (docs/performance.md).
local INTEGRATOR = "runge_kutta_nystrom4"

-- ---- Theory: the two-link closed forms -------------------------------------------------------

local function jacobian_closed_form(q, l1, l2)
  local s1, c1 = math.sin(q[1]), math.cos(q[1])
  local s12, c12 = math.sin(q[1] + q[2]), math.cos(q[1] + q[2])
  return mat{ { -l1 * s1 - l2 * s12, -l2 * s12 }, { l1 * c1 + l2 * c12, l2 * c12 } }
end

--- g(q) of the uniform-rod arm (1 kg, 1 m rods: lc = 0.5 m).
local function gravity(q)
  local c1, c12 = math.cos(q[1]), math.cos(q[1] + q[2])
  return vec{ (0.5 + 1.0) * G * c1 + 0.5 * G * c12, 0.5 * G * c12 }
end

-- ---- Runs ------------------------------------------------------------------------------------

local function gains_of(p)
  return { stiffness = vec(p.stiffness), damping = vec(p.damping), joint_damping = vec(p.joint_damping),
           gravity_compensation = p.gravity_compensation }
end

local function run_jt(student, p, plant, label, trajectory)
  return osclab.simulate{
    plant = plant, model = plant,
    controller = student.jacobian_transpose,
    gains = gains_of(p),
    trajectory = trajectory or osclab.set_point{ x = vec(p.target) },
    q0 = vec(p.q0),
    duration = p.duration, rate = RATE, label = label or "Jacobian transpose",
    integrator = INTEGRATOR,
  }
end

-- ---- Experiments -----------------------------------------------------------------------------

local function jacobian_experiment(student, p, _)
  local worst, worst_case = 0, ""
  for _, case in ipairs(p.cases) do
    local q, l1, l2 = vec{ case[1], case[2] }, case[3], case[4]
    local J = student.jacobian(q, l1, l2)
    local rows, cols = J:size()
    if rows ~= 2 or cols ~= 2 then
      return { deviation = math.huge, worst = string.format("jacobian returned a %dx%d matrix, expected 2x2", rows, cols) }
    end
    local d = (J - jacobian_closed_form(q, l1, l2)):norm()
    if not (d <= worst) then
      worst = d
      worst_case = string.format("q = (%g, %g), l1 = %g, l2 = %g", case[1], case[2], l1, l2)
    end
  end
  return { deviation = worst, worst = worst_case }
end

--- The same command along x (target 0.3 m in from the tip) at the singular pose and from a
--- bent elbow: ignored at the first, obeyed from the second.
local function singular_x(student, p, run)
  local res = run_jt(student, p, flat_arm, "Jacobian transpose at q = (0, 0)")
  local x = res:channel("x")
  local moved = 0
  for k = 1, #x do
    moved = math.max(moved, math.sqrt((x[k][1] - x[1][1]) ^ 2 + (x[k][2] - x[1][2]) ^ 2))
  end
  local pb = {}
  for k, v in pairs(p) do pb[k] = v end
  pb.q0 = p.bent_q0
  local c1, c12 = math.cos(pb.q0[1]), math.cos(pb.q0[1] + pb.q0[2])
  local s1, s12 = math.sin(pb.q0[1]), math.sin(pb.q0[1] + pb.q0[2])
  local tip = { L1 * c1 + L2 * c12, L1 * s1 + L2 * s12 }
  pb.target = { tip[1] + (p.target[1] - (L1 + L2)), tip[2] }
  local bent = run_jt(student, pb, flat_arm, string.format("Jacobian transpose at q = (%g, %g)", pb.q0[1], pb.q0[2]))
  if run.plots then
    osclab.plot_xy{ results = { res, bent }, targets = { vec(p.target), vec(pb.target) },
                    title = "A command along x: ignored at the singular pose, obeyed with the elbow bent",
                    file = run.name .. "_xy.png" }
    res:plot{ "tau_cmd", title = "Torques at the singular pose (target along x)", file = run.name .. "_tau.png" }
    res:csv(run.name .. ".csv")
    bent:csv(run.name .. "_bent.csv")
  end
  return { result = res, moved = moved, bent = bent }
end

local function singular_y(student, p, run)
  local res = run_jt(student, p, flat_arm)
  local tau0 = res:channel("tau_cmd")[1]
  -- First sample: x = (l1 + l2, 0), xdot = 0, so F = K (x_d - x) and tau = J^T F with
  -- J = [[0, 0], [l1 + l2, l2]]: tau1 = (l1 + l2) Fy, tau2 = l2 Fy; Fx drops out.
  local Fy = p.stiffness[2] * (p.target[2] - 0)
  if run.plots then
    res:plot_xy{ title = "Singular pose, target up and in: y first, then x", target = vec(p.target),
                 file = run.name .. "_xy.png" }
    res:plot{ "tau_cmd", title = "Torques from the singular pose (target up and in)", file = run.name .. "_tau.png" }
    res:csv(run.name .. ".csv")
  end
  return { result = res, tau0 = vec{ tau0[1], tau0[2] }, expected_tau0 = vec{ (L1 + L2) * Fy, L2 * Fy },
           Fx = p.stiffness[1] * (p.target[1] - (L1 + L2)), Fy = Fy }
end

local function regulation(student, p, run)
  local res = run_jt(student, p, arm)
  if run.plots then
    res:plot_xy{ title = "Regulation with gravity compensation: a curved path", target = vec(p.target),
                 file = run.name .. "_xy.png" }
    res:plot{ "e", title = "Task error x_d - x", file = run.name .. "_error.png" }
    res:csv(run.name .. ".csv")
  end
  return { result = res, path = kit.tip_path(res, 10) }
end

local function gravity_sag(student, p, run)
  local res = run_jt(student, p, arm, "Jacobian transpose, no gravity compensation")
  local q = res.final_q
  -- At rest: J^T K (x_d - x) = g(q), so x_d - x = K^-1 J^-T g(q).
  local f = jacobian_closed_form(q, L1, L2):transpose():solve(gravity(q))
  local predicted = vec{ f[1] / p.stiffness[1], f[2] / p.stiffness[2] }
  local x = kit.final_x(res)
  if run.plots then
    local pc = kit.merge(p, { gravity_compensation = true })
    local compensated = run_jt(student, pc, arm, "Jacobian transpose + g(q)")
    osclab.plot_xy{ results = { compensated, res }, target = vec(p.target),
                    title = "With and without gravity compensation", file = run.name .. "_xy.png" }
    res:csv(run.name .. ".csv")
  end
  return { result = res, sag = vec(p.target) - vec{ x[1], x[2] }, predicted = predicted }
end

--- Lab 04's line out of the workspace (y = 0.3, out to x = 2.05): the Jacobian transpose
--- beside the inverse Jacobian, on the same path from the same state.
local function near_singular(student, p, run)
  local line = osclab.straight_line{ from = vec(p.from), to = vec(p.target), duration = p.move_time }
  local pq = kit.merge(p, { q0 = kit.two_link_ik(p.from, L1, L2) })
  local res = run_jt(student, pq, arm, nil, line)
  local qd = res:channel("qd")
  local peak_qd = 0
  for k = 1, #qd do peak_qd = math.max(peak_qd, math.abs(qd[k][1]), math.abs(qd[k][2])) end
  -- At rest J^T K (x_d - x) = 0 with x_d out of reach needs a singular J and K (x_d - x) along
  -- the arm: the tip ends stretched out towards the target, at (l1 + l2) x_d / |x_d|.
  local to = vec(p.target)
  local stretched = to * ((L1 + L2) / to:norm())
  local out = { result = res, peak_qd = peak_qd, final_x = kit.final_x(res), stretched = stretched }
  if run.plots then
    -- Lab 04's controller on the same task (the engine's built-in one, plain inverse).
    local ij = osclab.simulate{
      plant = arm, model = arm,
      controller = osclab.inverse_jacobian{ kp = vec{ 200, 200 }, kv = vec{ 30, 30 },
                                            joint_damping = vec{ 0.5, 0.5 }, gravity_compensation = true },
      trajectory = line, q0 = vec(pq.q0), duration = p.duration, rate = RATE,
      torque_limit = vec{ 50, 50 }, label = "inverse Jacobian (lab 04)", integrator = INTEGRATOR,
    }
    osclab.plot_xy{ results = { res, ij }, target = to,
                    title = "A line out of reach: Jacobian transpose vs inverse Jacobian", file = run.name .. "_xy.png" }
    osclab.plot{ results = { res, ij }, channel = "qd", title = "Joint speeds on the line out of reach",
                 file = run.name .. "_qd.png" }
    osclab.plot{ results = { res, ij }, channel = "tau", title = "Torques on the line out of reach",
                 file = run.name .. "_tau.png" }
    res:csv(run.name .. ".csv")
    ij:csv(run.name .. "_inverse_jacobian.csv")
    out.inverse_jacobian = ij
    local qdi = ij:channel("qd")
    out.inverse_jacobian_peak_qd = 0
    for k = 1, #qdi do
      out.inverse_jacobian_peak_qd = math.max(out.inverse_jacobian_peak_qd, math.abs(qdi[k][1]), math.abs(qdi[k][2]))
    end
  end
  return out
end

-- ---- Parameters and checks -------------------------------------------------------------------

local GAINS = { stiffness = { 300, 300 }, damping = { 25, 25 }, joint_damping = { 0.5, 0.5 },
                gravity_compensation = true }
local function params(extra) return kit.merge(GAINS, extra) end

local function jacobian_check(out, _, c)
  -- No worst case when every case is exact (each deviation 0): say so rather than "(worst at )".
  local where = out.worst ~= "" and "worst at " .. out.worst or "0 in every case"
  return osclab.expect.at_most(out.deviation, c.tolerance, "largest ||J - J_closed_form|| (" .. where .. ")")
end

local function singular_y_check(out, _, c)
  local ok, detail = osclab.expect.near(out.tau0, out.expected_tau0, c.tolerance,
    string.format("first torques [N m] for Fx = %g N, Fy = %g N", out.Fx, out.Fy))
  return ok, detail
end

local function regulation_check(out, ref, c)
  -- Same law, same plant: two correct solutions differ by rounding only (the run is stable, so
  -- 1e-16 differences stay far below 1e-6 m).
  local distance, at = kit.path_distance(out.path, ref.path)
  return osclab.expect.all(
    { osclab.expect.completed(out.result) },
    { osclab.expect.at_most(out.result.final_error, c.tolerance, "final ||x_d - x|| [m]") },
    { osclab.expect.at_most(distance, 1e-6, string.format(
        "largest distance from the reference solution's tip path (at t = %.2f s) [m]", (at - 1) * 0.01)) })
end

return osclab.lab{
  id       = "03_jacobian_transpose",
  title    = "Lab 03: Jacobian transpose control",
  handout  = "../docs/labs/03_jacobian_transpose.md",
  starter  = "../starters/03_jacobian_transpose.lua",
  solution = "../solutions/03_jacobian_transpose.lua",

  functions = {
    { name = "jacobian", result = "matrix", receives = "q: joint angles (2), l1, l2: link lengths [m]",
      returns = "J: the 2x2 Jacobian", points = 2 },
    { name = "jacobian_transpose", result = "vector",
      receives = "ctx: q, qd, x, xdot, x_d, J, g; gains stiffness, damping, joint_damping, gravity_compensation",
      returns = "tau: joint torques, vector (2) [N m]", points = 10 },
  },

  experiments = {
    { name = "jacobian", controller = "-", task = "J at 5 poses", uses = { "jacobian" },
      params = { cases = { { 0, 0, 1, 1 }, { 0.3, 0.5, 1, 1 }, { -1.2, 2.0, 1, 1 }, { 2.5, -0.7, 1, 1 },
                           { 0.9, -2.8, 1, 1 } } },
      run = jacobian_experiment },
    { name = "singular_x", controller = "Jacobian transpose", task = "q = (0, 0), target (1.7, 0), no gravity",
      uses = { "jacobian_transpose" },
      params = params{ q0 = { 0, 0 }, target = { 1.7, 0 }, bent_q0 = { 0, 0.5 }, duration = 2.0 },
      run = singular_x },
    { name = "singular_y", controller = "Jacobian transpose", task = "q = (0, 0), target (1.9, 0.1), no gravity",
      uses = { "jacobian_transpose" },
      params = params{ q0 = { 0, 0 }, target = { 1.9, 0.1 }, duration = 3.0 }, run = singular_y },
    { name = "regulation", controller = "JT + g(q)", task = "set point (0.9, 1.1)",
      uses = { "jacobian_transpose" },
      params = params{ q0 = { -0.4, 1.6 }, target = { 0.9, 1.1 }, duration = 4.0 }, run = regulation },
    { name = "gravity_sag", controller = "JT, no g(q)", task = "set point (0.9, 1.1)",
      uses = { "jacobian_transpose" },
      params = params{ q0 = { -0.4, 1.6 }, target = { 0.9, 1.1 }, duration = 5.0, gravity_compensation = false },
      run = gravity_sag },
    { name = "near_singular", controller = "JT + g(q)", task = "line y = 0.3 out to x = 2.05 (lab 04's)",
      uses = { "jacobian_transpose" },
      params = params{ from = { 1.2, 0.3 }, target = { 2.05, 0.3 }, move_time = 1.5, duration = 4.0 },
      run = near_singular },
  },

  checks = {
    { name = "jacobian matches the closed form", experiment = "jacobian", points = 1, tolerance = 1e-12,
      message = "J should be [[-l1 s1 - l2 s12, -l2 s12], [l1 c1 + l2 c12, l2 c12]]",
      check = jacobian_check },
    { name = "jacobian with other lengths and poses", experiment = "jacobian", points = 1,
      visibility = "hidden", tolerance = 1e-12,
      params = { cases = { { 0.7, 0.2, 0.7, 1.3 }, { -2.1, 1.1, 1.5, 0.4 }, { 3.0, -3.0, 0.25, 2.0 },
                           { 1.0, 0.0, 2.0, 1.0 } } },
      message = "J should use the link lengths l1 and l2 it is given",
      check = jacobian_check },
    { name = "singular pose: a command along x is ignored", experiment = "singular_x", points = 2,
      -- At q = (0, 0) sin 0 = 0 exactly, so J^T (Fx, 0) is exactly zero and the arm, at rest
      -- without gravity, never moves: any torque at all shows up far above 1e-9.
      tolerance = 1e-9,
      message = "at q = (0, 0), F = (Fx, 0) must produce no torque (J^T's first column is zero) and the arm must not move; with the elbow bent the same command must move the tip to the target",
      check = function(out, _, c)
        return osclab.expect.all({ osclab.expect.completed(out.result) },
          { osclab.expect.at_most(out.result.peak_torque, c.tolerance, "peak |tau| [N m]") },
          { osclab.expect.at_most(out.moved, c.tolerance, "largest tip displacement [m]") },
          -- Off the singular pose the same command is obeyed: with the elbow at 0.5 rad the tip
          -- reaches the target 0.3 m in (Takegaki-Arimoto: settled in 0.4 s, 3e-9 m after 2 s).
          { osclab.expect.at_most(out.bent.final_error, 1e-3,
                                  "final ||x_d - x|| of the same command with the elbow bent [m]") })
      end },
    { name = "singular pose: tau1 = (l1 + l2) Fy, tau2 = l2 Fy", experiment = "singular_y", points = 2,
      tolerance = 1e-9,  -- exact arithmetic at q = 0: only rounding of K * 0.1
      message = "at q = (0, 0) the first torques must be ((l1 + l2) Fy, l2 Fy) whatever Fx is",
      check = singular_y_check },
    { name = "singular pose: other target and stiffness", experiment = "singular_y", points = 1,
      visibility = "hidden", tolerance = 1e-9,
      params = { target = { 1.6, -0.15 }, stiffness = { 450, 250 }, damping = { 30, 20 } },
      message = "at q = (0, 0) the first torques must be ((l1 + l2) Fy, l2 Fy) whatever Fx is",
      check = singular_y_check },
    { name = "regulation with gravity compensation", experiment = "regulation", points = 2,
      -- Asymptotically stable (Takegaki-Arimoto): after 4 s the error is below 1e-4 m.
      tolerance = 1e-3,
      message = "with g(q) compensated the tip should settle within 1 mm and follow the reference's path",
      check = regulation_check },
    { name = "regulation elsewhere, anisotropic stiffness", experiment = "regulation", points = 1,
      visibility = "hidden", tolerance = 1e-3,
      params = { q0 = { 1.4, -1.2 }, target = { -0.5, 1.3 }, stiffness = { 400, 250 }, damping = { 30, 20 } },
      message = "with g(q) compensated the tip should settle within 1 mm and follow the reference's path",
      check = regulation_check },
    { name = "no compensation: sag K^-1 J^-T g", experiment = "gravity_sag", points = 1,
      tolerance = 0.01,
      message = "without gravity compensation the tip should hang short of the target by K^-1 J^-T g(q)",
      check = function(out, _, c)
        local ok, detail = osclab.expect.completed(out.result)
        if not ok then return false, detail end
        -- 1 % of the sag (~4 cm) and the integrator's accuracy; the transient has died out after 5 s.
        return osclab.expect.near(out.sag, out.predicted, c.tolerance * out.predicted:norm() + 1e-6,
                                  "sag x_d - x [m]")
      end },
    { name = "calm near full reach", experiment = "near_singular", points = 1,
      -- The reference peaks at 2.5 rad/s and 23 N m on this line; lab 04's plain inverse
      -- on it reaches 18 rad/s, commanding 1e5 N m (and diverges without the 50 N m limit). The tip should end stretched
      -- out towards the target (1 cm: the approach onto the singular pose is slow).
      tolerance = 1e-2,
      message = "on a line out of reach the Jacobian transpose should stay calm (joint speeds below 4 rad/s, torques below 40 N m) and stop stretched out towards the target",
      check = function(out, _, c)
        return osclab.expect.all({ osclab.expect.completed(out.result) },
          { osclab.expect.at_most(out.peak_qd, 4.0, "peak |qd| [rad/s]") },
          { osclab.expect.at_most(out.result.peak_torque, 40, "peak |tau| [N m]") },
          { osclab.expect.near(out.final_x, out.stretched, c.tolerance,
                               "where the tip stops, against (l1 + l2) x_d / |x_d| [m]") })
      end },
  },

  summary = function(outcomes)
    local lines = {}
    local y = outcomes.singular_y
    if y and y.tau0 then
      lines[#lines + 1] = string.format(
        "Singular pose q = (0, 0): F = (%g, %g) N gives tau = (%.6g, %.6g) N m; (l1 + l2) Fy = %g, l2 Fy = %g",
        y.Fx, y.Fy, y.tau0[1], y.tau0[2], y.expected_tau0[1], y.expected_tau0[2])
    end
    local s = outcomes.gravity_sag
    if s and s.sag then
      lines[#lines + 1] = string.format("Gravity sag: (%.4f, %.4f) m, predicted K^-1 J^-T g = (%.4f, %.4f) m",
        s.sag[1], s.sag[2], s.predicted[1], s.predicted[2])
    end
    local n = outcomes.near_singular
    if n and n.peak_qd then
      local line = string.format("Line out of reach: Jacobian transpose peak |qd| %.2f rad/s, peak |tau| %.1f N m",
                                 n.peak_qd, n.result.peak_torque)
      if n.inverse_jacobian then
        line = line .. string.format("; inverse Jacobian peak |qd| %.2f rad/s, peak |tau| %.1f N m",
                                     n.inverse_jacobian_peak_qd, n.inverse_jacobian.peak_torque)
      end
      lines[#lines + 1] = line
    end
    return lines
  end,
}
