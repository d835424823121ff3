-- Lab 10: redundancy on the 7-joint arm after the Franka Emika Panda: its 6-D pose task under
-- operational space control, with dynamically consistent null-space tasks (Khatib 1987): a
-- posture, joint-limit avoidance by the gradient of a limit potential, and a selection of the
-- task's directions (the rows not selected left to the null space). Beyond the lecture notes.
-- Handout: docs/labs/10_panda_redundancy.md
--
-- References: Lambda against the engine's (Simbody's M and J, the engine's own inverse; for
-- selected rows (S Lambda^-1 S^T)^-1); Jbar and N^T through their defining properties; the
-- limit gradient against central differences of the potential; closed loop against theory: with
-- a perfect model each controlled row obeys e'' + Kv e' + Kp e = 0 whatever the null space does
-- (a set point from rest keeps the orientation error on one axis, so the rotation vector follows
-- it too), self-motion leaves the pose where it is, at rest N^T M (q_p - q) = 0, and the joints
-- stay inside their ranges.

local arm = osclab.panda_arm()
local N = arm.dof                                  -- 7 joints
-- Every run is a closed loop sampled at 1 kHz: the fixed-step Runge-Kutta-Nystrom integrator
-- (internal step 1 ms) agrees with the error-controlled default there and is faster
-- (docs/performance.md).
local INTEGRATOR = "runge_kutta_nystrom4"
local kit = osclab.labkit   -- the lab helper library (docs/authoring.md)
local model_at, copy, figures = kit.model_at, kit.merge, kit.figures
local READY = arm:pose("ready")
local LOWER, UPPER = vec.zeros(N), vec.zeros(N)
for i, link in ipairs(arm.links) do LOWER[i], UPPER[i] = link.lower_limit, link.upper_limit end

-- ---- Helpers ---------------------------------------------------------------------------------

--- The pose error the student's controller receives: e = (p_d - p, log(R_d R^T)), the rotation
--- vector of the rotation still to go (the orientation rows of x_d are R_d's rotation vector).
local function pose_error(ctx)
  local xd, x = ctx.x_d, ctx.x
  local eo = osclab.orientation_error(osclab.exp_map{ xd[4], xd[5], xd[6] }, ctx.R)
  return vec{ xd[1] - x[1], xd[2] - x[2], xd[3] - x[3], eo[1], eo[2], eo[3] }
end

--- The student's law as a controller: each sample hands it the context and the pose error.
local function controller_of(student)
  return { name = "redundant_controller",
           torque = function(ctx) return student.redundant_controller(ctx, pose_error(ctx)) end }
end

--- What ctx.gains holds: task gains per row (Kv = 2 sqrt(Kp): critical damping, unless given),
--- the rows controlled, the posture and its gains, the limit term's gain and the joint ranges.
local function gains_of(p)
  local kp = type(p.kp) == "table" and vec(p.kp) or vec.ones(6) * p.kp
  local kv = vec.zeros(6)
  for i = 1, 6 do kv[i] = 2 * math.sqrt(kp[i]) end
  return { kp = kp, kv = kv, directions = vec(p.directions or { 1, 1, 1, 1, 1, 1 }),
           posture = vec(p.posture), posture_kp = p.posture_kp, posture_kv = p.posture_kv,
           limit_k = p.limit_k or 0, lower = LOWER, upper = UPPER }
end

--- A run of the student's law from q0 along `trajectory`, with the gains of p (gains_of).
local function run_student(student, p, q0, trajectory, duration, label)
  return osclab.simulate{ integrator = INTEGRATOR, plant = arm, controller = controller_of(student),
                          gains = gains_of(p), trajectory = trajectory, q0 = q0, duration = duration, label = label }
end

--- The unit vector spanning the kernel of the pose Jacobian at q (the direction of self-motion).
local function self_motion_direction(q)
  local J = model_at(arm, q).J
  local P = mat.identity(N) - J:pinv() * J            -- projector onto the kernel: rank 1
  local best = P:col(1)
  for j = 2, N do if P:col(j):norm() > best:norm() then best = P:col(j) end end
  return best:normalized()
end

--- A pose set point: the start pose moved by dp [m] and turned by the rotation vector turn [rad].
local function pose_target(q0, dp, turn)
  local m0 = arm:model(q0)   -- with R, the flange's orientation
  local Rd = osclab.exp_map(vec(turn)) * m0.R
  local r = osclab.log_map(Rd)
  return vec{ m0.x[1] + dp[1], m0.x[2] + dp[2], m0.x[3] + dp[3], r[1], r[2], r[3] }, Rd
end

--- Largest |e_i(t) - e_i(0) (1 + w_i t) exp(-w_i t)| over the rows in `rows`, relative to the
--- size of those rows' initial error; w_i = sqrt(Kp_i) (critical damping, from rest).
local function closed_form_deviation(res, kp, rows)
  local t, e = res:channel("t"), res:channel("e")
  local size = 0
  for _, i in ipairs(rows) do size = size + e[1][i] ^ 2 end
  size = math.sqrt(size)
  local worst, at = 0, 0
  for k = 1, #t do
    for _, i in ipairs(rows) do
      local w = math.sqrt(kp[i])
      local d = math.abs(e[k][i] - e[1][i] * (1 + w * t[k]) * math.exp(-w * t[k])) / size
      if d > worst then worst, at = d, t[k] end
    end
  end
  return worst, at
end

--- Largest norm of the position rows and of the orientation rows of e over a run.
local function pose_motion(res)
  local e = res:channel("e")
  local pos, ori = 0, 0
  for k = 1, e.rows do
    pos = math.max(pos, math.sqrt(e[k][1] ^ 2 + e[k][2] ^ 2 + e[k][3] ^ 2))
    ori = math.max(ori, math.sqrt(e[k][4] ^ 2 + e[k][5] ^ 2 + e[k][6] ^ 2))
  end
  return pos, ori
end

--- Each joint's closest approach to its range's ends over a run (negative: past a limit).
local function limit_margins(res)
  local q = res:channel("q")
  local margin = vec.ones(N) * math.huge
  for k = 1, q.rows do
    for i = 1, N do margin[i] = math.min(margin[i], UPPER[i] - q[k][i], q[k][i] - LOWER[i]) end
  end
  return margin
end

--- The smallest entry of v and its index.
local function smallest(v)
  local at = 1
  for i = 2, #v do if v[i] < v[at] then at = i end end
  return v[at], at
end

--- |N^T M (q_p - q)| at a state, with the exact N^T of the full pose task.
local function posture_residual(q, posture)
  local model = model_at(arm, q)
  local J, Mq = model.J, model.M
  local Jbar = Mq:solve(J:transpose()) * model.Lambda
  local NT = mat.identity(N) - J:transpose() * Jbar:transpose()
  return (NT * (Mq * (vec(posture) - q))):norm()
end

local function fits(A, rows, cols)
  return mat.is_matrix(A) and A.rows == rows and A.cols == cols
end

-- ---- Experiments -----------------------------------------------------------------------------

--- Potential of the limit term (the handout's H), for the central differences of its gradient.
local function limit_potential(q)
  local h = 0
  for i = 1, N do
    h = h + (UPPER[i] - LOWER[i]) ^ 2 / (4 * (UPPER[i] - q[i]) * (q[i] - LOWER[i]))
  end
  return h
end

--- Experiment 1: the functions at sampled states, through their defining properties. Each gets
--- the engine's inputs (not the student's previous outputs), so one mistake costs one check.
local function properties(student, p, _)
  local worst = { selection = 0, lambda = 0, jbar = 0, consistency = 0, idempotence = 0, rank = 0, gradient = 0 }
  local case = {}
  local function note(key, value, where)
    if value ~= value then value = math.huge end        -- NaN counts as the worst
    if value > worst[key] then worst[key], case[key] = value, where end
  end
  local index = vec{ 1, 2, 3, 4, 5, 6 }
  for s, q in ipairs(p.states) do
    q = vec(q)
    local model = model_at(arm, q)
    local Mq, Minv = model.M, model.M:inverse()
    for _, d in ipairs(p.patterns) do
      local where = string.format("state %d, directions {%s}", s, table.concat(d, ","))
      local rows = {}
      for i = 1, 6 do if d[i] ~= 0 then rows[#rows + 1] = i end end
      local k = #rows
      -- S: k x 6, S x = the marked entries of x in order, S S^T = I.
      local S = student.selection_matrix(vec(d))
      if not fits(S, k, 6) then
        note("selection", math.huge, where .. string.format(": S is %s, expected %d x 6",
             mat.is_matrix(S) and (S.rows .. " x " .. S.cols) or type(S), k))
      else
        note("selection", math.max((S * index - vec(rows)):norm(), (S * S:transpose() - mat.identity(k)):norm()), where)
      end
      local Sx = mat.zeros(k, 6)
      for r, i in ipairs(rows) do Sx[r][i] = 1 end
      local J = Sx * model.J
      -- For the selected rows Lambda_s^-1 = S Lambda^-1 S^T, with the engine's Lambda.
      local Lambda = (Sx * model.Lambda:inverse() * Sx:transpose()):inverse()
      local L = student.task_inertia(J, Mq)
      note("lambda", fits(L, k, k) and (L - Lambda):norm() / Lambda:norm() or math.huge, where)
      local Jbar = student.dynamically_consistent_inverse(J, Mq, Lambda)
      if fits(Jbar, N, k) then
        note("jbar", math.max((J * Jbar - mat.identity(k)):norm(),
                              (Mq * Jbar - J:transpose() * Lambda):norm() / (J:transpose() * Lambda):norm()), where)
      else
        note("jbar", math.huge, where .. ": Jbar is not 7 x " .. k)
      end
      local NT = student.null_space_projector(J, Minv * J:transpose() * Lambda)
      if fits(NT, N, N) then
        note("consistency", (J * Minv * NT):norm() / (J * Minv):norm(), where)
        note("idempotence", (NT * NT - NT):norm(), where)
        -- A projector's trace is its rank: n - m (this rules out N^T = 0, which is "consistent").
        note("rank", math.abs(NT:trace() - (N - k)), where)
      else
        note("consistency", math.huge, where .. ": N^T is not 7 x 7")
      end
    end
    -- grad H against central differences of H (h = 1e-6: truncation ~ h^2 H''', far below 1e-6).
    local grad = student.limit_gradient(q, LOWER, UPPER)
    local fd = vec.zeros(N)
    for i = 1, N do
      local h = 1e-6
      local up, down = vec(q), vec(q)
      up[i], down[i] = q[i] + h, q[i] - h
      fd[i] = (limit_potential(up) - limit_potential(down)) / (2 * h)
    end
    local size = math.max(fd:norm(), 1)
    note("gradient", (vec.is_vector(grad) and #grad == N) and (grad - fd):norm() / size or math.huge,
         string.format("state %d", s))
  end
  worst.case = case
  return worst
end

--- Experiment 2: hold the pose while the posture controller moves the arm along its self-motion
--- (the posture `along` rad from q0 in the kernel of J); the same with the pinv projector.
local function posture_hold(student, p, run)
  local q0 = vec(p.q0)
  local posture = q0 + p.along * self_motion_direction(q0)
  local hold = model_at(arm, q0).x
  local common = { integrator = INTEGRATOR, plant = arm, q0 = q0, duration = p.duration,
                   trajectory = osclab.set_point{ x = hold } }
  local res = osclab.simulate(copy(common, { controller = controller_of(student),
    gains = gains_of(copy(p, { posture = posture:totable() })), label = "dynamically consistent N^T" }))
  local out = { result = res, final_q = res.final_q, residual = posture_residual(res.final_q, posture) }
  out.position_motion, out.orientation_motion = pose_motion(res)
  out.joint_motion = (res.final_q - q0):norm(math.huge)
  if run.grading then return out end
  -- The same with the projector built from the pseudo-inverse (the lab's own law, for contrast).
  local G = gains_of(copy(p, { posture = posture:totable() }))
  local pinv = osclab.simulate(copy(common, { label = "pseudo-inverse projector",
    controller = function(ctx)
      local Mq, J, Jt = ctx.M, ctx.J, ctx.J:transpose()
      local Lambda = (J * Mq:solve(Jt)):inverse()
      local JbarT = (Mq:solve(Jt) * Lambda):transpose()
      local Fstar = ctx.xdd_d + G.kv:cmul(ctx.xd_d - ctx.xdot) + G.kp:cmul(pose_error(ctx))
      local F = Lambda * (Fstar - ctx.Jdqd) + JbarT * (ctx.Cqd + ctx.g)
      local NT_pinv = mat.identity(N) - Jt * (J * Jt):inverse() * J      -- I - J^T (J^+)^T
      local tau0 = Mq * (G.posture_kp * (G.posture - ctx.q) - G.posture_kv * ctx.qd) + ctx.Cqd + ctx.g
      return Jt * F + NT_pinv * tau0
    end }))
  out.pinv_position_motion, out.pinv_orientation_motion = pose_motion(pinv)
  out.plots_skipped = figures(run, function(f)
    f.view(res, { snapshots = 6, target = hold, title = "Self-motion: the elbow swings, the flange stays" })
    f.view(pinv, { snapshots = 6, target = hold, title = "The same with the pseudo-inverse projector" }, "_pinv")
    f.position_error({ res, pinv }, "Position error while the posture moves [m]")
    f.orientation_error({ res, pinv }, "Orientation error while the posture moves")
    f.joints({ res, pinv }, "Joint angles [rad]")
    f.csv(res)
    f.csv(pinv, "_pinv")
  end)
  return out
end

--- Experiment 3: a pose set point from rest while the posture settles; each row's error against
--- e_i(0) (1 + w_i t) exp(-w_i t).
local function set_point(student, p, run)
  local q0 = vec(p.q0)
  local target = pose_target(q0, p.move, p.turn)
  local res = run_student(student, p, q0, osclab.set_point{ x = target }, p.duration, "pose set point + posture")
  local kp = gains_of(p).kp
  local out = { result = res, final_q = res.final_q }
  out.position_deviation, out.position_t = closed_form_deviation(res, kp, { 1, 2, 3 })
  out.orientation_deviation, out.orientation_t = closed_form_deviation(res, kp, { 4, 5, 6 })
  out.plots_skipped = figures(run, function(f)
    f.position_error(res, "Position error p_d - p (closed form: e0 (1 + wn t) exp(-wn t) per row)")
    f.orientation_error(res, "Orientation error log(R_d R^T) (on one axis: e0 (1 + wn t) exp(-wn t))")
    f.view(res, { snapshots = 5, target = target, title = "Pose set point, posture in the null space" })
    f.joints(res, "Joint angles (the posture settles in the null space)")
    f.csv(res)
  end)
  return out
end

--- Experiment 4: the pose turned about the base's z axis, which drives joint p.joint towards its
--- limit; null-space damping only, with the limit term (gain p.limit_k) and without it.
local function joint_limits(student, p, run)
  local q0 = vec(READY)
  q0[p.joint] = p.start
  local m0 = arm:model(q0)
  local Rz = osclab.exp_map{ 0, 0, p.turn }
  local p0 = vec{ m0.x[1], m0.x[2], m0.x[3] }
  local traj = osclab.pose_trajectory{ path = osclab.straight_line{ from = p0, to = Rz * p0, duration = p.move },
                                       from = m0.R, to = Rz * m0.R, duration = p.move }
  local function go(k, label)
    return run_student(student, copy(p, { posture = q0:totable(), limit_k = k }), q0, traj, p.move + p.settle, label)
  end
  local with = go(p.limit_k, "with the limit term")
  local without = go(0, "without it")
  local out = { result = with, final_q = with.final_q, free_final_q = without.final_q }
  out.margin, out.margin_joint = smallest(limit_margins(with))
  out.free_margin = limit_margins(without)[p.joint]
  out.pose_error = with.max_error
  out.free_pose_error = without.max_error
  out.plots_skipped = figures(run, function(f)
    f.joints({ with, without }, string.format("Joint %d (range %.4f .. %.4f rad): with and without the limit term",
                                              p.joint, LOWER[p.joint], UPPER[p.joint]), p.joint)
    f.position_error({ with, without }, "Position error along the turn [m]")
    f.orientation_error({ with, without }, "Orientation error along the turn")
    f.view({ with, without }, { snapshots = 5, title = "The pose turned about z: with and without the limit term" })
    f.csv(with)
    f.csv(without, "_without")
  end)
  return out
end

--- Experiment 5: only some rows controlled (p.directions); a position set point from rest while
--- the posture settles. The selected rows follow the closed form; the others drift.
local function selection(student, p, run)
  local q0 = vec(p.q0)
  local target = pose_target(q0, p.move, { 0, 0, 0 })      -- the start's orientation
  local res = run_student(student, p, q0, osclab.set_point{ x = target }, p.duration,
                          "rows " .. table.concat(p.directions, " "))
  local kp = gains_of(p).kp
  local selected, free = {}, {}
  for i = 1, 6 do
    if p.directions[i] ~= 0 then selected[#selected + 1] = i elseif i > 3 then free[#free + 1] = i end
  end
  local out = { result = res, final_q = res.final_q }
  out.deviation, out.deviation_t = closed_form_deviation(res, kp, { 1, 2, 3 })
  -- The orientation rows: the free ones drift with the posture, a selected one (the yaw row) is back at 0 at the end.
  local e = res:channel("e")
  out.drift, out.held = 0, 0
  for k = 1, e.rows do
    for _, i in ipairs(free) do out.drift = math.max(out.drift, math.abs(e[k][i])) end
  end
  for _, i in ipairs(selected) do
    if i > 3 then out.held = math.max(out.held, math.abs(e[e.rows][i])) end
  end
  out.plots_skipped = figures(run, function(f)
    f.position_error(res, "Position error: the selected rows, on the closed form [m]")
    f.orientation_error(res, "Orientation error: the free rows drift with the posture")
    f.joints(res, "Joint angles")
    f.csv(res)
  end)
  return out
end

-- ---- Parameters ------------------------------------------------------------------------------

local BASE = { kp = 100, posture_kp = 25, posture_kv = 10 }
local STATES = { READY:totable(), { 0.4, -0.3, -0.5, -1.9, 0.6, 1.9, -0.4 }, { -1.2, 0.7, 0.9, -2.6, -1.4, 2.8, 1.5 } }
local HIDDEN_STATES = { { 2.6, -1.5, 2.2, -0.4, 2.5, 0.3, -2.7 }, { -0.8, 1.2, -1.6, -1.1, 1.0, 3.2, 0.2 } }
local PATTERNS = { { 1, 1, 1, 1, 1, 1 }, { 1, 1, 1, 0, 0, 0 }, { 1, 1, 1, 0, 0, 1 } }
local HIDDEN_PATTERNS = { { 1, 1, 1, 1, 1, 1 }, { 0, 1, 1, 1, 0, 1 } }
local OTHER = { 0.3, -0.5, 0.2, -2.0, 0.3, 1.8, 0.5 }
local HOLD = copy(BASE, { q0 = READY:totable(), along = 0.8, duration = 2.0 })
local SET_POINT = copy(BASE, { q0 = READY:totable(), move = { 0.08, -0.06, -0.05 }, turn = { 0.18, -0.24, 0.12 },
                               posture = { 0.5, -0.6, -0.4, -2.2, -0.3, 1.9, 1.2 }, duration = 1.5 })
local LIMITS = copy(BASE, { joint = 1, start = 2.7, turn = 1.0, move = 1.5, settle = 0.5, posture_kp = 0,
                            limit_k = 0.3 })
local SELECTION = copy(BASE, { q0 = READY:totable(), directions = { 1, 1, 1, 0, 0, 0 }, move = { 0.1, -0.08, -0.05 },
                               posture = { 0.5, -0.6, -0.4, -2.2, -0.3, 1.9, 1.2 }, duration = 1.5 })

-- ---- Checks ----------------------------------------------------------------------------------

-- Property checks are identities of linear algebra: round-off only (1e-9, relative); the limit
-- gradient against central differences (h = 1e-6) to 1e-6 relative.
local function property(field, what)
  return function(out, _, c)
    local detail = string.format("%s: expected <= %.0e, seen %.1e", what, c.tolerance, out[field] or math.huge)
    if type(out.case) == "table" and out.case[field] then detail = detail .. " (" .. out.case[field] .. ")" end
    return (out[field] or math.huge) <= c.tolerance, detail
  end
end

-- Closed-loop tolerances. With a perfect model the decoupling is exact at each sample; between
-- samples (1 kHz zero-order hold) the pose leaks: 1.3e-5 m and 4.5e-5 rad in the reference while
-- the joints travel 0.55 rad (0.77 rad in all); the pseudo-inverse projector moves it by 0.04 m
-- and 2.4 rad. The closed form holds to 2e-3 of the step in the reference (1.4e-3 with the
-- position rows alone). At rest |N^T M (q_p - q)| is 2.6e-5 in the reference after 2 s; without
-- C qd + g in tau0 it is 0.29. The runs of a right solution match the reference's to round-off,
-- so 1e-3 rad on the final joint angles tells a different null-space law.
local HOLD_TOL, CLOSED_FORM, SAME_Q = 5e-4, 1e-2, 1e-3

local function completed(out)
  return osclab.expect.completed(out.result)
end

local function same_q(out, ref, what)
  return osclab.expect.near(out.final_q, ref.final_q, SAME_Q, what or "final q, against the reference's [rad]")
end

return osclab.lab{
  id       = "10_panda_redundancy",
  title    = "Lab 10: redundancy on a 7-joint arm (Panda): null-space posture, joint limits, task directions",
  handout  = "../docs/labs/10_panda_redundancy.md",
  starter  = "../starters/10_panda_redundancy.lua",
  solution = "../solutions/10_panda_redundancy.lua",

  functions = {
    { name = "selection_matrix", result = "matrix", receives = "directions (6: 1 controlled, 0 free)", returns = "S (k x 6)" },
    { name = "task_inertia", result = "matrix", receives = "J (k x 7), M (7 x 7)", returns = "Lambda (k x k)" },
    { name = "dynamically_consistent_inverse", result = "matrix", receives = "J, M, Lambda", returns = "Jbar (7 x k)" },
    { name = "null_space_projector", result = "matrix", receives = "J, Jbar", returns = "N^T (7 x 7)" },
    { name = "limit_gradient", result = "vector", receives = "q, lower, upper (7 each)", returns = "grad H (7)" },
    { name = "redundant_controller", result = "vector",
      receives = "ctx (q, qd, x_d, xd_d, xdd_d, xdot, M, Cqd, g, J, Jdqd, gains), e (pose error, 6)", returns = "tau (7)" },
  },

  experiments = {
    { name = "properties", controller = "-", task = "S, Lambda, Jbar, N^T, grad H at 3 states",
      uses = { "selection_matrix", "task_inertia", "dynamically_consistent_inverse", "null_space_projector", "limit_gradient" },
      params = { states = STATES, patterns = PATTERNS }, run = properties },
    { name = "posture_hold", controller = "pose + posture", task = "pose held, self-motion",
      uses = { "redundant_controller" }, params = HOLD, run = posture_hold },
    { name = "set_point", controller = "pose + posture", task = "pose set point from rest",
      uses = { "redundant_controller" }, params = SET_POINT, run = set_point },
    { name = "joint_limits", controller = "pose + limits", task = "pose turned, q1 near its limit",
      uses = { "redundant_controller" }, params = LIMITS, run = joint_limits },
    { name = "selection", controller = "position + posture", task = "position set point, orientation free",
      uses = { "redundant_controller" }, params = SELECTION, run = selection },
  },

  checks = {
    { name = "S picks the marked rows", experiment = "properties", points = 1, tolerance = 1e-12,
      message = "selection_matrix should give the k x 6 rows of the identity marked 1, in order (S x = the marked entries of x)",
      check = property("selection", "max(|S (1..6) - marked indices|, |S S^T - I|)") },
    { name = "Lambda = (J M^-1 J^T)^-1, all rows and selected ones", experiment = "properties", points = 2, tolerance = 1e-9,
      message = "task_inertia should equal the engine's Lambda (for selected rows: (S Lambda^-1 S^T)^-1)",
      check = property("lambda", "|Lambda - Lambda_engine| / |Lambda_engine|") },
    { name = "Jbar is the mass-weighted right inverse", experiment = "properties", points = 1, tolerance = 1e-9,
      message = "J Jbar should be I and M Jbar should equal J^T Lambda",
      check = property("jbar", "max(|J Jbar - I|, |M Jbar - J^T Lambda| / |J^T Lambda|)") },
    { name = "N^T is dynamically consistent", experiment = "properties", points = 2, tolerance = 1e-9,
      message = "J M^-1 N^T should vanish, N^T N^T should equal N^T, and N^T should have rank n - m (7 - k)",
      check = function(out, _, c)
        return osclab.expect.all(property("consistency", "|J M^-1 N^T| / |J M^-1|")(out, nil, c),
                                 property("idempotence", "|N^T N^T - N^T|")(out, nil, c),
                                 property("rank", "|trace(N^T) - (n - m)|")(out, nil, c))
      end },
    { name = "grad H against differences of H", experiment = "properties", points = 1, tolerance = 1e-6,
      message = "limit_gradient should be the gradient of H(q) = sum (u - l)^2 / (4 (u - q) (q - l))",
      check = property("gradient", "|grad H - central differences| / max(|grad H|, 1)") },
    { name = "properties at other states (hidden)", experiment = "properties", points = 1,
      visibility = "hidden", tolerance = 1e-9, params = { states = HIDDEN_STATES, patterns = HIDDEN_PATTERNS },
      message = "S, Lambda, Jbar, N^T and grad H should hold at other configurations and other selections",
      check = function(out, _, c)
        local ok = true
        for _, f in ipairs{ "selection", "lambda", "jbar", "consistency", "idempotence", "rank" } do
          ok = ok and (out[f] or math.huge) <= c.tolerance
        end
        ok = ok and (out.gradient or math.huge) <= 1e-6
        return ok, string.format("S %.1e, Lambda %.1e, Jbar %.1e, J M^-1 N^T %.1e, N^T N^T - N^T %.1e, rank %.1e "
                                 .. "(each <= %.0e), grad H %.1e (<= 1e-6)", out.selection or math.huge,
                                 out.lambda or math.huge, out.jbar or math.huge, out.consistency or math.huge,
                                 out.idempotence or math.huge, out.rank or math.huge, c.tolerance, out.gradient or math.huge)
      end },
    { name = "the pose holds while the posture moves", experiment = "posture_hold", points = 2, tolerance = HOLD_TOL,
      message = "posture torques N^T tau0 must not move the flange",
      check = function(out, _, c)
        local ok, detail = completed(out)
        if not ok then return false, detail end
        return osclab.expect.all(osclab.expect.at_most(out.position_motion, c.tolerance, "largest position error [m]"),
                                 osclab.expect.at_most(out.orientation_motion, c.tolerance, "largest orientation error [rad]"),
                                 osclab.expect.at_least(out.joint_motion, 0.3, "largest joint travel [rad]"))
      end },
    { name = "the posture settles where N^T M (q_p - q) = 0", experiment = "posture_hold", points = 1, tolerance = 1e-3,
      message = "at rest the null-space part of the posture error should vanish, in the reference's pose",
      check = function(out, ref, c)
        local ok, detail = completed(out)
        if not ok then return false, detail end
        return osclab.expect.all(osclab.expect.at_most(out.residual, c.tolerance, "|N^T M (q_p - q)| at the end [kg m^2]"),
                                 same_q(out, ref))
      end },
    { name = "self-motion from another pose, other posture gains (hidden)", experiment = "posture_hold", points = 1,
      visibility = "hidden", tolerance = HOLD_TOL, params = { q0 = OTHER, along = -0.6, posture_kp = 36, posture_kv = 12 },
      message = "the pose should hold and the posture settle as the reference's from another pose",
      check = function(out, ref, c)
        local ok, detail = completed(out)
        if not ok then return false, detail end
        return osclab.expect.all(osclab.expect.at_most(math.max(out.position_motion, out.orientation_motion), c.tolerance,
                                                       "largest pose error [m, rad]"), same_q(out, ref))
      end },
    { name = "the pose error follows the closed form while the posture moves", experiment = "set_point", points = 2,
      tolerance = CLOSED_FORM, message = "each row should follow e_i(0) (1 + wn t) exp(-wn t), whatever the null space does",
      check = function(out, ref, c)
        local ok, detail = completed(out)
        if not ok then return false, detail end
        return osclab.expect.all(
          osclab.expect.at_most(out.position_deviation, c.tolerance,
            string.format("position rows: largest |e_i - e_i,closed form| / |e_p(0)| (t = %.3f s)", out.position_t)),
          osclab.expect.at_most(out.orientation_deviation, c.tolerance,
            string.format("orientation rows: largest |e_i - e_i,closed form| / |e_o(0)| (t = %.3f s)", out.orientation_t)),
          same_q(out, ref))
      end },
    { name = "set point elsewhere, other gains per row (hidden)", experiment = "set_point", points = 1,
      visibility = "hidden", tolerance = CLOSED_FORM,
      params = { q0 = OTHER, kp = { 64, 100, 144, 81, 121, 169 }, move = { -0.05, 0.07, 0.04 }, turn = { -0.1, 0.2, 0.25 },
                 posture = { 0.0, -0.2, 0.5, -1.7, 0.6, 1.6, 0.0 }, posture_kp = 16, posture_kv = 8 },
      message = "the closed form with Kp = (64, 100, 144, 81, 121, 169), another target and posture",
      check = function(out, ref, c)
        local ok, detail = completed(out)
        if not ok then return false, detail end
        return osclab.expect.all(osclab.expect.at_most(math.max(out.position_deviation, out.orientation_deviation), c.tolerance,
                                                       "largest |e_i - e_i,closed form| / |e(0)|"), same_q(out, ref))
      end },
    { name = "every joint stays inside its range", experiment = "joint_limits", points = 2, tolerance = 0.02,
      message = "with the limit term every joint should keep 0.02 rad from its limits",
      check = function(out, _, c)
        local ok, detail = completed(out)
        if not ok then return false, detail end
        return osclab.expect.at_least(out.margin, c.tolerance,
          string.format("closest approach to a limit [rad] (joint %d)", out.margin_joint or 0))
      end },
    { name = "the limit term leaves the pose undisturbed", experiment = "joint_limits", points = 1, tolerance = HOLD_TOL,
      message = "the limit term acts in the null space: the pose should track its path as closely as without it",
      check = function(out, _, c)
        local ok, detail = completed(out)
        if not ok then return false, detail end
        return osclab.expect.at_most(out.pose_error, c.tolerance, "largest pose error with the limit term [m, rad]")
      end },
    { name = "with and without the term, as the reference", experiment = "joint_limits", points = 1, tolerance = SAME_Q,
      message = "the null-space motion (k grad H, and nothing with k = 0) should be the reference's",
      check = function(out, ref, c)
        local ok, detail = completed(out)
        if not ok then return false, detail end
        return osclab.expect.all(same_q(out, ref, "final q with the term [rad]"),
          osclab.expect.near(out.free_final_q, ref.free_final_q, c.tolerance, "final q without the term [rad]"),
          osclab.expect.at_most(out.free_pose_error, HOLD_TOL, "largest pose error without the term [m, rad]"))
      end },
    { name = "the lower limit, another gain (hidden)", experiment = "joint_limits", points = 1, visibility = "hidden",
      tolerance = 0.02, params = { start = -2.7, turn = -1.0, move = 1.2, limit_k = 0.6 },
      message = "joint 1 near its lower limit, turned towards it: it should stay inside, as the reference's",
      check = function(out, ref, c)
        local ok, detail = completed(out)
        if not ok then return false, detail end
        return osclab.expect.all(osclab.expect.at_least(out.margin, c.tolerance, "closest approach to a limit [rad]"),
                                 osclab.expect.at_most(out.pose_error, HOLD_TOL, "largest pose error [m, rad]"),
                                 same_q(out, ref))
      end },
    { name = "the selected rows follow the closed form", experiment = "selection", points = 2, tolerance = CLOSED_FORM,
      message = "with the position rows selected, the position error should follow e_i(0) (1 + wn t) exp(-wn t)",
      check = function(out, _, c)
        local ok, detail = completed(out)
        if not ok then return false, detail end
        return osclab.expect.at_most(out.deviation, c.tolerance,
          string.format("largest |e_i - e_i,closed form| / |e_p(0)| (t = %.3f s)", out.deviation_t))
      end },
    { name = "the free rows are left to the null space", experiment = "selection", points = 1, tolerance = 0.1,
      message = "the orientation rows not selected should drift as the posture moves (and the arm end as the reference's)",
      check = function(out, ref, c)
        local ok, detail = completed(out)
        if not ok then return false, detail end
        return osclab.expect.all(osclab.expect.at_least(out.drift, c.tolerance, "largest free orientation row [rad]"),
                                 same_q(out, ref))
      end },
    { name = "position and yaw, other gains (hidden)", experiment = "selection", points = 1, visibility = "hidden",
      tolerance = CLOSED_FORM, params = { directions = { 1, 1, 1, 0, 0, 1 }, kp = { 144, 100, 64, 1, 1, 121 },
                                          move = { -0.06, 0.1, 0.03 }, posture_kp = 36, posture_kv = 12 },
      message = "rows x, y, z and the rotation about z selected, Kp = (144, 100, 64, -, -, 121): the position follows "
                .. "the closed form, the yaw row stays at 0, the others drift",
      check = function(out, ref, c)
        local ok, detail = completed(out)
        if not ok then return false, detail end
        return osclab.expect.all(osclab.expect.at_most(out.deviation, c.tolerance, "largest |e_i - e_i,closed form| / |e_p(0)|"),
                                 osclab.expect.at_most(out.held, 1e-3, "yaw row at the end [rad]"),
                                 osclab.expect.at_least(out.drift, 0.05, "largest free orientation row [rad]"),
                                 same_q(out, ref))
      end },
  },

  summary = function(o)
    local lines = {}
    local h = o.posture_hold
    if h and h.position_motion and h.pinv_position_motion then
      lines[#lines + 1] = string.format("Self-motion with the pose held: joints moved up to %.3f rad; the flange moved %.1e m, "
        .. "%.1e rad (your N^T) against %.2f m, %.2f rad (the pseudo-inverse projector)", h.joint_motion,
        h.position_motion, h.orientation_motion, h.pinv_position_motion, h.pinv_orientation_motion)
      lines[#lines + 1] = string.format("  |N^T M (q_p - q)| at rest: %.1e", h.residual)
    end
    local l = o.joint_limits
    if l and l.margin then
      lines[#lines + 1] = string.format("Joint limits: closest approach %.3f rad with the limit term (joint %d), "
        .. "joint %d %s by %.3f rad without it; pose error %.1e with, %.1e without", l.margin, l.margin_joint,
        LIMITS.joint, l.free_margin < 0 and "past its limit" or "inside", math.abs(l.free_margin), l.pose_error,
        l.free_pose_error)
    end
    local s = o.selection
    if s and s.drift then
      lines[#lines + 1] = string.format("Selection (position rows): closed form to %.1e; the free orientation rows drifted %.3f rad",
                                        s.deviation, s.drift)
    end
    return kit.plot_notes(o, lines)   -- and a note for each experiment whose plots were skipped
  end,
}
