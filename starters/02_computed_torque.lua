-- Lab 02: joint computed torque on the two-link arm. Handout: docs/labs/02_computed_torque.md
--   cp starters/02_computed_torque.lua my02.lua
--   osclab labs/02_computed_torque.lua --solution my02.lua
--   osclab grade labs/02_computed_torque.lua my02.lua
local M = {}

--- Computed torque (lecture notes, eq. 2):
---   tau = M(q) (qdd_d + Kv (qd_d - qd) + Kp (q_d - q)) + C(q,qd) qd + g(q)
---@param ctx osclab.Context  ctx.q, ctx.qd, ctx.q_d, ctx.qd_d, ctx.qdd_d (vectors of 2);
---                           the model: ctx.M (2x2), ctx.Cqd, ctx.g (vectors);
---                           ctx.gains.kp, ctx.gains.kv: the diagonal gains as vectors of 2
---@return osclab.Vec tau     joint torques [N m], a vector of 2
function M.computed_torque(ctx)
  -- Hints:
  -- * Vectors add and subtract with + and -, and a matrix times a vector is ctx.M * v.
  -- * A diagonal gain times a vector is element by element: kp:cmul(e)
  --   (or mat.diag(kp) * e).
  -- * The model's terms are already evaluated at the measured state: don't recompute them.
  return vec{ 0, 0 }
end

return M
