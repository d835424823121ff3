-- @ID@ reference solution.
local M = {}

--- tau = Kp (q_d - q) - Kd qd + g(q)
function M.pd_gravity(ctx)
  return ctx.gains.kp * (ctx.q_d - ctx.q) - ctx.gains.kd * ctx.qd + ctx.g
end

return M
