-- Lab 07 starter: the comparison (handout: docs/labs/07_comparison.md).
-- Copy this file, fill in the two functions, and run
--   osclab labs/07_comparison.lua --solution my07.lua
local M = {}

--- Cartesian computed torque (section 5), general form:
---   Lambda = (J M^-1 J^T)^-1 (given as ctx.Lambda), Jbar = M^-1 J^T Lambda,
---   mu = Jbar^T C qd - Lambda Jdot qd, p = Jbar^T g,
---   F' = xdd_d + Kv (xd_d - xdot) + Kp (x_d - x),  F = Lambda F' + mu + p,  tau = J^T F.
---@param ctx osclab.Context  ctx.J, ctx.M, ctx.Cqd, ctx.g, ctx.Jdqd, ctx.Lambda, ctx.x, ctx.xdot,
---                           ctx.x_d, ctx.xd_d, ctx.xdd_d, ctx.gains.kp, ctx.gains.kv (vectors of 2)
---@return osclab.Vec tau
function M.cartesian_computed_torque(ctx)
  -- Hint: your lab 06 controller is the same law; a:cmul(b) multiplies element-wise.
  return vec{ 0, 0 }
end

--- Theory's steady-state error of a set-point run with a wrong model (see the handout's table).
---@param controller string  "joint_pd", "joint_computed_torque", "joint_space_ik",
---                          "inverse_jacobian", "jacobian_transpose", "cartesian_computed_torque"
---@param data table         { J = mat, Mhat = mat, dg = vec (g - ghat), kp = vec (the diagonal gain) }
---@return osclab.Vec        joint error q_d - q for the joint controllers, task error x_d - x otherwise
function M.predicted_steady_state_error(controller, data)
  -- Hint: at rest only the proportional term and the gravity error are left in each law.
  return vec{ 0, 0 }
end

return M
