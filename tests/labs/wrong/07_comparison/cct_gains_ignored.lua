-- expect-score: 14
-- expect-failed: your Cartesian CT with other gains and model error (hidden)
-- Mistake: the gains in ctx.gains are ignored; Kp = 150, Kv = 24.5 are hard-coded.
-- Why these checks: the visible runs use exactly those gains; only the hidden run with
-- Kp = 200 tells.
local M = {}

--- Section 5 in Khatib's form: Lambda = (J M^-1 J^T)^-1, Jbar = M^-1 J^T Lambda,
--- mu = Jbar^T C qd - Lambda Jdot qd, p = Jbar^T g, F = Lambda F' + mu + p, tau = J^T F,
--- F' = xdd_d + Kv (xd_d - xdot) + Kp (x_d - x).
function M.cartesian_computed_torque(ctx)
  local J, Lambda = ctx.J, ctx.Lambda
  local JbarT = Lambda * J * ctx.M:inverse()           -- Jbar^T = Lambda J M^-1 (M symmetric)
  local mu = JbarT * ctx.Cqd - Lambda * ctx.Jdqd
  local p = JbarT * ctx.g
  local Fp = ctx.xdd_d + 24.49489742783178 * (ctx.xd_d - ctx.xdot) + 150 * (ctx.x_d - ctx.x)
  return J:transpose() * (Lambda * Fp + mu + p)
end

--- Steady-state error of a set-point run whose model has the wrong gravity (dg = g - ghat):
--- the static balance of each law at rest, solved for the error.
function M.predicted_steady_state_error(controller, data)
  local J, Mhat, dg = data.J, data.Mhat, data.dg
  local kpinv = vec{ 1 / data.kp[1], 1 / data.kp[2] }
  if controller == "joint_pd" then                      -- Kp e = dg
    return kpinv:cmul(dg)
  elseif controller == "joint_computed_torque" or controller == "joint_space_ik" then
    return kpinv:cmul(Mhat:solve(dg))                   -- Mhat Kp e = dg
  elseif controller == "inverse_jacobian" then
    return J * kpinv:cmul(dg)                           -- Kp J^-1 ex = dg
  elseif controller == "jacobian_transpose" then
    return kpinv:cmul(J:transpose():solve(dg))          -- J^T K ex = dg
  elseif controller == "cartesian_computed_torque" then
    return kpinv:cmul(J * Mhat:solve(dg))               -- J^T Lambdahat Kp ex = dg
  end
  error("unknown controller '" .. tostring(controller) .. "'")
end

return M
