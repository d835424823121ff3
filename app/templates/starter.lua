-- @ID@ starter: implement the functions below, then
--   osclab labs/@ID@.lua --solution my_@ID@.lua
local M = {}

--- Joint PD control with gravity compensation: tau = Kp (q_d - q) - Kd qd + g(q)
---@param ctx osclab.Context  the control sample: ctx.q, ctx.qd, ctx.q_d, ctx.g, ctx.gains.kp, ctx.gains.kd
---@return osclab.Vec tau     the joint torques (2)
function M.pd_gravity(ctx)
  -- Hint: a number times a vector is a vector; ctx.g is the model's gravity torque g(q).
  return vec{ 0, 0 }
end

return M
