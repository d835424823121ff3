-- Lab 03: Jacobian transpose control. Handout: docs/labs/03_jacobian_transpose.md
--   cp starters/03_jacobian_transpose.lua my03.lua
--   osclab labs/03_jacobian_transpose.lua --solution my03.lua
--   osclab grade labs/03_jacobian_transpose.lua my03.lua
local M = {}

--- The Jacobian of the planar two-link arm (q1 measured from +x, q2 relative to link 1):
---   x = l1 cos q1 + l2 cos(q1 + q2),   y = l1 sin q1 + l2 sin(q1 + q2),   J = d(x, y) / d(q1, q2)
---@param q osclab.Vec   joint angles (2) [rad]
---@param l1 number      upper-arm length [m]
---@param l2 number      forearm length [m]
---@return osclab.Mat J  2 x 2
function M.jacobian(q, l1, l2)
  -- Hints: differentiate x and y by hand; build the matrix row by row with mat{ {a, b}, {c, d} }.
  -- The lab calls this with other lengths than 1 m: use l1 and l2.
  return mat{ { 0, 0 }, { 0, 0 } }
end

--- Jacobian transpose control (lecture notes, section 4.2):
---   F = K (x_d - x) - D xdot,   tau = J^T F - Dq qd   (+ g(q) when gravity compensation is on)
---@param ctx osclab.Context  ctx.q, ctx.qd, ctx.x, ctx.xdot, ctx.x_d, ctx.J, ctx.g;
---                           ctx.gains.stiffness (K), .damping (D), .joint_damping (Dq): vectors of 2;
---                           ctx.gains.gravity_compensation: a boolean
---@return osclab.Vec tau     joint torques [N m], a vector of 2
function M.jacobian_transpose(ctx)
  -- Hints:
  -- * Diagonal gains act element by element: gains.stiffness:cmul(ctx.x_d - ctx.x).
  -- * The transpose is ctx.J:transpose(); a matrix times a vector is a vector.
  -- * Only add ctx.g when ctx.gains.gravity_compensation is true: one experiment turns it off.
  return vec{ 0, 0 }
end

return M
