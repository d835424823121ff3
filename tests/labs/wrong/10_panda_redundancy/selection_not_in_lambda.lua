-- expect-score: 20
-- expect-failed: the selected rows follow the closed form
-- expect-failed: the free rows are left to the null space
-- expect-failed: position and yaw, other gains (hidden)
-- Mistake: the selection applied to F only: Lambda, Jbar and N^T of the full 6-row J, and the rows not selected zeroed in F (F = S^T S (Lambda (F* - Jdot qd) + Jbar^T (C qd + g))).
-- Why these checks: with rows zeroed in F but Lambda of all six rows the position rows are not decoupled: they
-- leave the closed form, and the free rows are not the reference's; the full-pose runs are right.
local M = {}

--- S (k x 6): the rows of the identity whose direction is marked 1, in order; S x picks them.
function M.selection_matrix(directions)
  local rows = {}
  for i = 1, #directions do
    if directions[i] ~= 0 then rows[#rows + 1] = i end
  end
  local S = mat.zeros(#rows, #directions)
  for r, i in ipairs(rows) do S[r][i] = 1 end
  return S
end

--- Lambda = (J M^-1 J^T)^-1, the inertia felt along the task's rows (m x m).
function M.task_inertia(J, Mq)
  return (J * Mq:solve(J:transpose())):inverse()
end

--- Jbar = M^-1 J^T Lambda, the mass-weighted right inverse of J (n x m).
function M.dynamically_consistent_inverse(J, Mq, Lambda)
  return Mq:solve(J:transpose()) * Lambda
end

--- N^T = I - J^T Jbar^T: torques N^T tau0 cause no task acceleration (n x n).
function M.null_space_projector(J, Jbar)
  local _, n = J:size()    -- rows, columns
  return mat.identity(n) - J:transpose() * Jbar:transpose()
end

--- The gradient of H(q) = sum_i (u_i - l_i)^2 / (4 (u_i - q_i) (q_i - l_i)), which is 1 per joint
--- at mid-range and grows without bound at either limit:
--- dH/dq_i = (u_i - l_i)^2 (2 q_i - u_i - l_i) / (4 (u_i - q_i)^2 (q_i - l_i)^2).
function M.limit_gradient(q, lower, upper)
  local grad = vec.zeros(#q)
  for i = 1, #q do
    local d_up, d_low = upper[i] - q[i], q[i] - lower[i]    -- distances to the two limits
    grad[i] = (d_up + d_low) ^ 2 * (d_low - d_up) / (4 * (d_up * d_low) ^ 2)
  end
  return grad
end

--- tau = Js^T F + N^T tau0 on the selected rows of the pose task (Js = S J):
---   F* = S (xdd_d + Kv (xd_d - xdot) + Kp e),  F = Lambda (F* - S Jdot qd) + Jbar^T (C qd + g),
---   tau0 = M (Kp0 (q_p - q) - Kv0 qd - k grad H(q)) + C qd + g.
function M.redundant_controller(ctx, e)
  local Mq = ctx.M
  local G = ctx.gains
  local S = M.selection_matrix(G.directions)
  local J = ctx.J
  local Lambda = M.task_inertia(J, Mq)
  local Jbar = M.dynamically_consistent_inverse(J, Mq, Lambda)
  local NT = M.null_space_projector(J, Jbar)
  local Fstar = ctx.xdd_d + G.kv:cmul(ctx.xd_d - ctx.xdot) + G.kp:cmul(e)
  local F = S:transpose() * S * (Lambda * (Fstar - ctx.Jdqd) + Jbar:transpose() * (ctx.Cqd + ctx.g))
  local a0 = G.posture_kp * (G.posture - ctx.q) - G.posture_kv * ctx.qd
             - G.limit_k * M.limit_gradient(ctx.q, G.lower, G.upper)
  local tau0 = Mq * a0 + ctx.Cqd + ctx.g
  return J:transpose() * F + NT * tau0
end

return M
