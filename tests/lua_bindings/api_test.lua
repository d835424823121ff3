-- The Lua API end to end, as a lab script uses it (run by ctest through osclab_lua_test).
-- Each check compares a run with a fact of theory.md that holds independently of the code.

local function check(cond, ...)
  if not cond then error(string.format(...), 2) end
end

local arm = osclab.two_link_arm()

-- Cartesian computed torque to a set point from rest: the tip moves on a straight line
-- (theory.md), up to the zero-order hold and the integrator.
do
  local q0 = arm:pose("elbow_up")
  local x0 = arm:model(q0).x
  local target = vec{1.2, 0.9}
  local res = osclab.simulate{
    plant = arm, q0 = q0, duration = 1.5,
    controller = osclab.cartesian_computed_torque{ kp = 225, kv = 30 },
    trajectory = osclab.set_point{ x = target },
  }
  check(res.status == "completed", "cartesian computed torque: %s", res.reason)
  local dir = (target - x0):normalized()
  local worst = 0
  for k = 1, res.samples do
    local x = res.x:row(k)
    local off = (x - x0) - dir * (x - x0):dot(dir)   -- distance from the line through x0 and target
    worst = math.max(worst, off:norm())
  end
  check(worst < 1e-4, "tip left the straight line by %g m", worst)
  check(res.final_error < 1e-4, "final error %g", res.final_error)
end

-- Alpha-beta on the spring-mass-damper with a wrong spring: e = (q - qhat) x^3 / (mhat kp).
do
  local plant = osclab.spring_mass_damper{ mass = 1, damping = 0.5, stiffness = 1 }
  local model = plant:with{ stiffness = 0.5 }
  local kp = 100
  local res = osclab.simulate{ plant = plant, model = model, duration = 4,
    controller = osclab.alpha_beta{ kp = kp, kv = 20 }, trajectory = osclab.set_point{ q = {1} } }
  local e = 0                                          -- fixed point of e = (q - qhat) (1 - e)^3 / (m kp)
  for _ = 1, 50 do e = (1 - 0.5) * (1 - e)^3 / (1 * kp) end
  check(math.abs(res.e[res.samples] - e) < 1e-6, "steady-state error %.9g, theory %.9g", res.e[res.samples], e)
end

-- PD with gravity compensation and a payload the model does not know: Kp e = g(q) - ghat(q).
do
  local plant = arm:with{ payload = 0.3 }
  local kp = 400
  local res = osclab.simulate{ plant = plant, model = arm, duration = 4,
    controller = osclab.joint_pd{ kp = kp, kv = 40, gravity_compensation = true },
    trajectory = osclab.set_point{ q = {0.5, 0.3} } }
  local q = res.final_q
  local dg = plant:model(q).g - arm:model(q).g
  local e = vec{0.5, 0.3} - q
  check((kp * e - dg):norm() < 1e-5, "Kp e = %s, dg = %s", tostring(kp * e), tostring(dg))
end

-- The same Lua function controller twice gives the same run (no state leaks between samples or runs).
do
  local function law(ctx) return ctx.gains.k * (ctx.q_d - ctx.q) - 5 * ctx.qd + ctx.g end
  local function run()
    return osclab.simulate{ plant = arm, controller = law, gains = { k = 50 }, duration = 0.5,
                            trajectory = osclab.set_point{ q = {0.2, 0.1} } }
  end
  local a, b = run(), run()
  check(a.q == b.q and a.tau == b.tau, "two identical runs differ")
  check(a.label == "function defined at " .. debug.getinfo(law, "S").short_src .. ":" .. debug.getinfo(law, "S").linedefined,
        "label %s", a.label)
end

-- A diverging run is a result, not an error: a positive-feedback law blows up.
do
  local res = osclab.simulate{ plant = arm, duration = 5, max_joint_speed = 50,
    controller = function(ctx) return 200 * ctx.qd + 500 * ctx.q + vec{1, 1} end }
  check(res.status == "diverged", "status %s", res.status)
  check(res.reason:find("exceeds") ~= nil, "reason %q", res.reason)
  check(res.end_time < 5, "end time %g", res.end_time)
end

-- CSV files land in the output folder and are whole.
do
  local res = osclab.simulate{ plant = arm, controller = osclab.zero_torque(), duration = 0.1 }
  local path = res:csv("free_fall.csv")
  local f = assert(io.open(path))
  local header = f:read("l")
  local rows = 0
  for _ in f:lines() do rows = rows + 1 end
  f:close()
  check(header:find("q1 %[rad%]") ~= nil, "header %q", header)
  check(rows == res.samples, "%d rows for %d samples", rows, res.samples)
end

-- require "osclab" is the global table.
check(require("osclab") == osclab, "require 'osclab'")
