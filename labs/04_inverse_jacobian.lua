-- Lab 04: inverse Jacobian control, its blow-up near singular poses, and damped least squares
-- (lecture notes, section 4.1 and example 4.2.1). Handout: docs/labs/04_inverse_jacobian.md
--
-- The student writes damped_inverse(J, lambda) = J^T (J J^T + lambda^2 I)^-1 and
--   inverse_jacobian(ctx): tau = Kp J* (x_d - x) + Kv J* (xd_d - xdot) - Dq qd + g(q).
-- Checks compare against theory (shared/notes/theory.md): the SVD form of J*, convergence away
-- from singular poses, the unbounded joint speeds of the plain inverse where the path leaves the
-- workspace, and the damped arm coming to rest stretched out towards the target.

local L1, L2 = 1.0, 1.0
local TORQUE_LIMIT = 50
local arm = osclab.two_link_arm{ l1 = L1, l2 = L2, torque_limit = TORQUE_LIMIT }
local kit = osclab.labkit
local RATE = 1000
-- Every run is a closed loop sampled at 1 kHz: the fixed-step Runge-Kutta-Nystrom integrator
-- (internal step 1 ms) agrees with the error-controlled default to 1e-8 there and is faster
-- (docs/performance.md).
local INTEGRATOR = "runge_kutta_nystrom4"

-- ---- Theory ----------------------------------------------------------------------------------

--- J* from the singular value decomposition J = U S V^T: V diag(s / (s^2 + lambda^2)) U^T.
--- An algorithm independent of the normal-equations form the student writes.
local function damped_inverse_svd(J, lambda)
  local U, s, V = J:svd()
  local d = {}
  for i = 1, #s do
    d[i] = (s[i] > 0 or lambda > 0) and s[i] / (s[i] ^ 2 + lambda ^ 2) or 0
  end
  return V * mat.diag(vec(d)) * U:transpose()
end

--- Quintic timing: the time at which a line of duration T has covered the fraction f.
local function quintic_time(f, T)
  local lo, hi = 0, 1
  for _ = 1, 60 do
    local s = (lo + hi) / 2
    if 10 * s ^ 3 - 15 * s ^ 4 + 6 * s ^ 5 < f then lo = s else hi = s end
  end
  return lo * T
end

-- ---- Runs ------------------------------------------------------------------------------------

local function run_ij(student, p, lambda, trajectory, label)
  return osclab.simulate{
    plant = arm, model = arm,
    controller = student.inverse_jacobian,
    gains = { kp = vec(p.kp), kv = vec(p.kv), joint_damping = vec(p.joint_damping), lambda = lambda },
    trajectory = trajectory,
    q0 = vec(p.q0),
    duration = p.duration, rate = RATE, label = label, integrator = INTEGRATOR,
  }
end

local function damped_inverse_experiment(student, p, _)
  local worst, worst_case = 0, ""
  for i, case in ipairs(p.cases) do
    local J, lambda = mat(case.J), case.lambda
    local got = student.damped_inverse(J, lambda)
    local expected = damped_inverse_svd(J, lambda)
    local rows, cols = got:size()
    local erows, ecols = expected:size()
    local d
    if rows ~= erows or cols ~= ecols then
      d = math.huge
    else
      d = (got - expected):norm() / math.max(1, expected:norm())
    end
    if not (d <= worst) then
      worst = d
      worst_case = string.format("case %d: J = %s, lambda = %g", i, tostring(J):gsub("%s+", " "), lambda)
    end
  end
  return { deviation = worst, worst = worst_case }
end

local function regulation(student, p, run)
  local res = run_ij(student, p, 0, osclab.set_point{ x = vec(p.target) }, "inverse Jacobian")
  if run.plots then
    res:plot_xy{ title = "Inverse Jacobian regulation away from singular poses", target = vec(p.target),
                 file = run.name .. "_xy.png" }
    res:plot{ "e", title = "Task error x_d - x", file = run.name .. "_error.png" }
    res:csv(run.name .. ".csv")
  end
  return { result = res, path = kit.tip_path(res, 10) }
end

--- The line that leaves the workspace, once with the plain inverse and once damped.
local function singular_line(student, p, run)
  local from, to = vec(p.from), vec(p.to)
  local line = osclab.straight_line{ from = from, to = to, duration = p.move_time }
  local pq = kit.merge(p, { q0 = kit.two_link_ik(p.from, L1, L2) })
  local plain = run_ij(student, pq, 0, line, "plain inverse (lambda = 0)")
  local damped = run_ij(student, pq, p.lambda, line, string.format("damped (lambda = %g)", p.lambda))

  -- Until the target reaches `inside` of the way to the workspace's edge the plain inverse must
  -- track; the largest tracking error over that stretch.
  local t, e = plain:channel("t"), plain:channel("e")
  local t_inside = quintic_time(p.inside, p.move_time)
  local early_error = 0
  for k = 1, #t do
    if t[k] > t_inside then break end
    early_error = math.max(early_error, math.sqrt(e[k][1] ^ 2 + e[k][2] ^ 2))
  end
  local function peak(res, channel)
    local m, largest = res:channel(channel), 0
    for k = 1, #m do largest = math.max(largest, math.abs(m[k][1]), math.abs(m[k][2])) end
    return largest
  end
  -- Where the damped arm comes to rest: stretched out towards the target, (l1 + l2) x_d / |x_d|
  -- (at rest J^T (J J^T + lambda^2 I)^-1 (x_d - x) = 0 needs a singular J and x_d - x along the arm).
  local reach = (L1 + L2) / to:norm()
  local stretched = vec{ to[1] * reach, to[2] * reach }
  if run.plots then
    plain:plot_xy{ title = "Plain inverse: the line leaves the workspace", target = to, file = run.name .. "_plain_xy.png" }
    damped:plot_xy{ title = "Damped least squares: stretched out, waiting", target = to, file = run.name .. "_dls_xy.png" }
    osclab.plot{ results = { plain, damped }, channel = "qd", title = "Joint speeds", file = run.name .. "_qd.png" }
    osclab.plot{ results = { plain, damped }, channel = "condition", title = "Condition number of J (log scale)",
                 log_y = true, file = run.name .. "_condition.png" }
    osclab.plot{ results = { plain, damped }, channel = "tau", title = "Applied torques (limit 50 N m)",
                 file = run.name .. "_tau.png" }
    plain:csv(run.name .. "_plain.csv")
    damped:csv(run.name .. "_dls.csv")
  end
  return {
    result = plain, plain = plain, damped = damped,
    early_error = early_error, t_inside = t_inside,
    plain_peak_qd = peak(plain, "qd"), damped_peak_qd = peak(damped, "qd"),
    plain_peak_tau_cmd = peak(plain, "tau_cmd"), damped_peak_tau_cmd = peak(damped, "tau_cmd"),
    damped_final_x = kit.final_x(damped),
    stretched = stretched,
  }
end

local function accuracy_cost(student, p, run)
  local line = osclab.straight_line{ from = vec(p.from), to = vec(p.to), duration = p.move_time }
  local pq = kit.merge(p, { q0 = kit.two_link_ik(p.from, L1, L2) })
  local plain = run_ij(student, pq, 0, line, "lambda = 0")
  local damped = run_ij(student, pq, p.lambda, line, string.format("lambda = %g", p.lambda))
  if run.plots then
    osclab.plot{ results = { plain, damped }, channel = "e", title = "Tracking error away from singular poses",
                 file = run.name .. "_error.png" }
  end
  return { result = damped, plain = plain, damped = damped }
end

-- ---- Parameters and checks -------------------------------------------------------------------

local GAINS = { kp = { 200, 200 }, kv = { 30, 30 }, joint_damping = { 0.5, 0.5 } }
local function params(extra) return kit.merge(GAINS, extra) end

local function damped_inverse_check(out, _, c)
  return osclab.expect.at_most(out.deviation, c.tolerance,
    "largest ||J* - V diag(s / (s^2 + lambda^2)) U^T|| / max(1, ||J*||) (worst: " .. out.worst .. ")")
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

local function blow_up_check(out, _, c)
  return osclab.expect.all(
    { osclab.expect.at_most(out.early_error, c.tolerance,
        string.format("max ||x_d - x|| until t = %.2f s, well inside the workspace [m]", out.t_inside)) },
    { osclab.expect.at_least(out.plain_peak_tau_cmd, 1e3,
        "peak commanded |tau| of the plain inverse at the edge [N m]") })
end

local function dls_check(out, _, c)
  return osclab.expect.all(
    { osclab.expect.completed(out.damped) },
    { osclab.expect.at_most(out.damped.saturated_samples, 0, "samples at the 50 N m torque limit with damping") },
    { osclab.expect.at_most(out.damped_peak_qd, 12, "peak |qd| with damping [rad/s]") },
    { osclab.expect.near(out.damped_final_x, out.stretched, c.tolerance,
                         "where the damped arm stops, against (l1 + l2) x_d / |x_d| [m]") })
end

local LINE = params{ from = { 1.2, 0.3 }, to = { 2.05, 0.3 }, move_time = 1.5, duration = 4.0, lambda = 0.2,
                     inside = 0.7 }

return osclab.lab{
  id       = "04_inverse_jacobian",
  title    = "Lab 04: inverse Jacobian control and damped least squares",
  handout  = "../docs/labs/04_inverse_jacobian.md",
  starter  = "../starters/04_inverse_jacobian.lua",
  solution = "../solutions/04_inverse_jacobian.lua",

  functions = {
    { name = "damped_inverse", result = "matrix", receives = "J: an m x n matrix, lambda: damping [m]",
      returns = "J*: the n x m damped least-squares inverse", points = 3 },
    { name = "inverse_jacobian", result = "vector",
      receives = "ctx: q, qd, x, xdot, x_d, xd_d, J, g; gains kp, kv, joint_damping, lambda",
      returns = "tau: joint torques, vector (2) [N m]", points = 7 },
  },

  experiments = {
    { name = "damped_inverse", controller = "-", task = "J* of 5 matrices", uses = { "damped_inverse" },
      params = { cases = {
        { J = { { -0.8, -0.3 }, { 1.5, 0.9 } }, lambda = 0 },        -- invertible: J* = J^-1
        { J = { { -0.8, -0.3 }, { 1.5, 0.9 } }, lambda = 0.1 },
        { J = { { 0, 0 }, { 2, 1 } }, lambda = 0.1 },                -- the notes' singular pose
        { J = { { 1e-4, 0 }, { 2, 1 } }, lambda = 0.05 },            -- almost singular
        { J = { { -0.5, -0.2, 0.1 }, { 1.2, 0.6, 0.3 } }, lambda = 0.05 },  -- redundant (2 x 3)
      } },
      run = damped_inverse_experiment },
    { name = "regulation", controller = "inverse Jacobian", task = "set point (0.9, 1.1)",
      uses = { "inverse_jacobian" },
      params = params{ q0 = { -0.4, 1.6 }, target = { 0.9, 1.1 }, duration = 4.0 }, run = regulation },
    { name = "singular_line", controller = "inverse Jacobian", task = "line y = 0.3 out to x = 2.05",
      uses = { "inverse_jacobian" }, params = LINE, run = singular_line },
    { name = "accuracy_cost", controller = "inverse Jacobian", task = "line (0.5, 1.2) -> (1.3, 0.2)",
      uses = { "inverse_jacobian" },
      params = params{ from = { 0.5, 1.2 }, to = { 1.3, 0.2 }, move_time = 1.0, duration = 1.5, lambda = 0.2 },
      run = accuracy_cost },
  },

  checks = {
    { name = "damped_inverse matches the SVD form", experiment = "damped_inverse", points = 2,
      tolerance = 1e-9,   -- both are exact formulas; 1e-9 leaves room for rounding in (J J^T)^-1
      message = "J* should be J^T (J J^T + lambda^2 I)^-1 (= J^-1 for lambda = 0), finite at singular J",
      check = damped_inverse_check },
    { name = "damped_inverse on other matrices", experiment = "damped_inverse", points = 1,
      visibility = "hidden", tolerance = 1e-9,
      params = { cases = {
        { J = { { 0.3, -1.1 }, { 0.7, 0.2 } }, lambda = 0 },
        { J = { { 0, 0 }, { 1.5, 0.5 } }, lambda = 0.2 },
        { J = { { 2, 1 }, { 4, 2 } }, lambda = 0.01 },
        { J = { { 0.2, 0.4, -0.1 }, { -0.3, 0.9, 0.5 } }, lambda = 0.3 },
      } },
      message = "J* should be J^T (J J^T + lambda^2 I)^-1",
      check = damped_inverse_check },
    { name = "regulation with the plain inverse", experiment = "regulation", points = 2,
      tolerance = 1e-3,
      message = "away from singular poses the tip should settle within 1 mm and follow the reference's path",
      check = regulation_check },
    { name = "regulation elsewhere", experiment = "regulation", points = 1, visibility = "hidden",
      tolerance = 1e-3,
      params = { q0 = { 1.3, -1.4 }, target = { -0.6, 1.2 }, kp = { 250, 150 }, kv = { 35, 25 } },
      message = "away from singular poses the tip should settle within 1 mm and follow the reference's path",
      check = regulation_check },
    { name = "plain inverse: tracks, then blows up at the edge", experiment = "singular_line", points = 1,
      -- While J is well conditioned the joint servo lags the line by 12 mm at most (no
      -- feed-forward, no M); at the edge J^-1 ~ 1/sin q2 turns centimetres into 1e5 N m
      -- commands (the reference: 1.2e5 N m; damped: 34 N m).
      tolerance = 2.5e-2,
      message = "lambda = 0 must be the plain inverse: it tracks inside the workspace, and at its edge commands torques above 1000 N m",
      check = blow_up_check },
    { name = "damped least squares: calm, stops stretched towards the target", experiment = "singular_line",
      points = 2,
      -- At rest the damped law needs J singular and x_d - x along the arm: the tip ends at
      -- (l1 + l2) x_d / |x_d| (the reference: within 1e-4 m after 2.5 s at rest). The reference
      -- never touches the torque limit and peaks at 6.2 rad/s; the plain inverse saturates for
      -- 2.5 s and peaks at 18 rad/s.
      tolerance = 5e-3,
      message = "with lambda > 0 the arm should stay below the torque limit and 12 rad/s, and stop stretched out towards the target",
      check = dls_check },
    { name = "damped least squares on another line", experiment = "singular_line", points = 1,
      visibility = "hidden", tolerance = 5e-3,
      params = { from = { 0.9, -0.5 }, to = { 1.9, -0.8 }, move_time = 1.2, lambda = 0.15 },
      message = "with lambda > 0 the arm should stay below the torque limit and 12 rad/s, and stop stretched out towards the target",
      check = dls_check },
  },

  summary = function(outcomes)
    local lines = {}
    local s = outcomes.singular_line
    if s and s.plain_peak_qd then
      lines[#lines + 1] = string.format(
        "Line out of the workspace: plain inverse peak |qd| %.1f rad/s, commanded |tau| %.3g N m; damped %.2f rad/s, %.3g N m",
        s.plain_peak_qd, s.plain_peak_tau_cmd, s.damped_peak_qd, s.damped_peak_tau_cmd)
      lines[#lines + 1] = string.format(
        "Damped arm stops at (%.4f, %.4f) m; stretched towards the target: (%.4f, %.4f) m",
        s.damped_final_x[1], s.damped_final_x[2], s.stretched[1], s.stretched[2])
    end
    local a = outcomes.accuracy_cost
    if a and a.plain then
      lines[#lines + 1] = string.format(
        "Away from singular poses: max tracking error %.2e m plain, %.2e m damped", a.plain.max_error, a.damped.max_error)
    end
    return lines
  end,
}
