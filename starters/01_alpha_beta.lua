-- Lab 01: alpha-beta partitioning on a nonlinear spring. Handout: docs/labs/01_alpha_beta.md
--   cp starters/01_alpha_beta.lua my01.lua            -- then fill in the function below
--   osclab labs/01_alpha_beta.lua --solution my01.lua -- practice run: table, checks, plots
--   osclab grade labs/01_alpha_beta.lua my01.lua      -- what the course grader will say
local M = {}

--- The alpha-beta controller of the notes' section 1:   f = alpha f' + beta
---   alpha = m_hat,   beta = b_hat xd + q_hat x^3,   f' = xdd_d + kv (xd_d - xd) + kp (x_d - x)
---@param ctx osclab.Context  ctx.q[1] = x [m], ctx.qd[1] = xd [m/s]; ctx.q_d, ctx.qd_d, ctx.qdd_d (vectors of 1);
---                           ctx.gains.kp, ctx.gains.kv (numbers); ctx.gains.m, .b, .q: YOUR MODEL
---@return osclab.Vec f       the force on the mass, a vector of one number [N]
function M.alpha_beta(ctx)
  -- Hints:
  -- * Everything is a vector of one element: x = ctx.q[1], x_d = ctx.q_d[1], and so on.
  -- * Take m_hat, b_hat, q_hat from ctx.gains, never the plant's numbers from the handout:
  --   the lab gives you wrong models on purpose, and the hidden checks other ones.
  -- * Build f' first, then alpha and beta; x^3 is x ^ 3 in Lua.
  -- * Return vec{ f }.
  return vec{ 0 }
end

return M
