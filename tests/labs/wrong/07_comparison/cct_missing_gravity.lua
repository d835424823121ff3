-- expect-score: 8
-- expect-failed: your Cartesian CT matches the built-in: set point
-- expect-failed: your Cartesian CT matches the built-in: line into the near-singular region
-- expect-failed: your Cartesian CT matches the built-in: circle
-- expect-failed: your Cartesian CT matches the built-in: set point with 20% mass error
-- expect-failed: your Cartesian CT matches the built-in: circle at 100 Hz
-- expect-failed: your Cartesian CT matches the built-in: line with the 25 N m limit
-- expect-failed: your Cartesian CT with other gains and model error (hidden)
-- Mistake: the Cartesian CT law leaves out p = Jbar^T g.
-- Why these checks: every run of the student's controller sags away from the built-in one's;
-- the predictions are right.
local M = {}

--- Section 5 in Khatib's form: Lambda = (J M^-1 J^T)^-1, Jbar = M^-1 J^T Lambda,
--- mu = Jbar^T C qd - Lambda Jdot qd, p = Jbar^T g, F = Lambda F' + mu + p, tau = J^T F,
--- F' = xdd_d + Kv (xd_d - xdot) + Kp (x_d - x).
function M.cartesian_computed_torque(ctx)
  local J, Lambda = ctx.J, ctx.Lambda
  local JbarT = Lambda * J * ctx.M:inverse()           -- Jbar^T = Lambda J M^-1 (M symmetric)
  local mu = JbarT * ctx.Cqd - Lambda * ctx.Jdqd
  local p = JbarT * ctx.g
  local Fp = ctx.xdd_d + ctx.gains.kv:cmul(ctx.xd_d - ctx.xdot) + ctx.gains.kp:cmul(ctx.x_d - ctx.x)
  return J:transpose() * (Lambda * Fp + mu)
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
