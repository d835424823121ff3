-- Reference solution of lab 04 (docs/labs/04_inverse_jacobian.md): inverse Jacobian control
-- (lecture notes, section 4.1) and damped least squares near singular poses.
local M = {}

--- J* = J^T (J J^T + lambda^2 I)^-1: the damped least-squares inverse. For lambda = 0 and an
--- invertible square J it is J^-1; for lambda > 0 it is finite even where J is singular.
function M.damped_inverse(J, lambda)
  local rows = J:size()
  local Jt = J:transpose()
  return Jt * (J * Jt + mat.identity(rows) * lambda ^ 2):inverse()
end

--- tau = Kp J* (x_d - x) + Kv J* (xd_d - xdot) - Dq qd + g(q),  J* = damped_inverse(J, lambda):
--- the Cartesian error turned into a joint error (x_d - x ~ J (q_d - q)) and servoed in joints.
function M.inverse_jacobian(ctx)
  local gains = ctx.gains
  local Jinv = M.damped_inverse(ctx.J, gains.lambda)
  return gains.kp:cmul(Jinv * (ctx.x_d - ctx.x))
       + gains.kv:cmul(Jinv * (ctx.xd_d - ctx.xdot))
       - gains.joint_damping:cmul(ctx.qd)
       + ctx.g
end

return M
