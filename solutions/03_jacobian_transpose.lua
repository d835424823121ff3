-- Reference solution of lab 03 (docs/labs/03_jacobian_transpose.md): Jacobian transpose
-- control (lecture notes, section 4.2 and example 4.2.1).
local M = {}

--- The planar two-link Jacobian (q1 from +x, q2 relative):
---   J = [[-l1 s1 - l2 s12, -l2 s12], [l1 c1 + l2 c12, l2 c12]]
function M.jacobian(q, l1, l2)
  local s1, c1 = math.sin(q[1]), math.cos(q[1])
  local s12, c12 = math.sin(q[1] + q[2]), math.cos(q[1] + q[2])
  return mat{ { -l1 * s1 - l2 * s12, -l2 * s12 },
              {  l1 * c1 + l2 * c12,  l2 * c12 } }
end

--- F = K (x_d - x) - D xdot,  tau = J^T F - Dq qd [+ g(q)]:
--- the torques that a spring-and-dashpot force on the hand would produce.
function M.jacobian_transpose(ctx)
  local gains = ctx.gains
  local F = gains.stiffness:cmul(ctx.x_d - ctx.x) - gains.damping:cmul(ctx.xdot)
  local tau = ctx.J:transpose() * F - gains.joint_damping:cmul(ctx.qd)
  if gains.gravity_compensation then
    tau = tau + ctx.g
  end
  return tau
end

return M
