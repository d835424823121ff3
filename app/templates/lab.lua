-- @ID@: @TITLE@
-- A lab script: `osclab labs/@ID@.lua` runs it (practice), `osclab grade labs/@ID@.lua FILE`
-- grades a solution with it. The format is described in docs/authoring.md.
local arm = osclab.two_link_arm()

-- One set-point run of the student's controller. `p` holds the experiment's params with the
-- check's params merged over them; `run.plots` is true in practice runs.
local function set_point(student, p, run)
  local plant = arm
  if p.payload > 0 then plant = arm:with{ payload = p.payload } end
  local res = osclab.simulate{
    plant      = plant,
    model      = arm,
    controller = student.pd_gravity,
    gains      = { kp = p.kp, kd = p.kd },
    trajectory = osclab.set_point{ q = vec(p.target) },
    q0         = vec(p.q0),
    duration   = p.duration,
  }
  if run.plots then res:csv(run.name .. ".csv") end
  return { result = res, final_q = res.final_q }
end

return osclab.lab{
  id       = "@ID@",
  title    = "@TITLE@",
  handout  = "../docs/labs/@ID@.md",
  starter  = "../starters/@ID@.lua",
  solution = "../solutions/@ID@.lua",

  functions = {
    { name = "pd_gravity", receives = "ctx: control context (q, qd, q_d, g, gains)",
      returns = "tau: joint torques, vector (2)", points = 6 },
  },

  experiments = {
    { name = "set_point", controller = "PD + gravity", task = "joint set point",
      uses = { "pd_gravity" },
      params = { target = { 1.0, -0.5 }, q0 = { 0.3, 0.5 }, kp = 100, kd = 20, payload = 0, duration = 3 },
      run = set_point },
  },

  checks = {
    { name = "settles at the set point", experiment = "set_point", points = 3, tolerance = 1e-3,
      message = "q should end within 1e-3 rad of q_d",
      check = function(out, _, c)  -- `_`: this check does not read the reference's outcome (no reference run)
        return osclab.expect.at_most(out.result.final_error, c.tolerance, "final error [rad]")
      end },
    { name = "same final pose as the reference", experiment = "set_point", points = 1, tolerance = 1e-6,
      message = "the run should end where the reference solution's does",
      check = function(out, ref, c)
        return osclab.expect.near(out.final_q, ref.final_q, c.tolerance, "final q [rad]")
      end },
    { name = "settles elsewhere, with a payload", experiment = "set_point", points = 2,
      visibility = "hidden", tolerance = 2e-2,
      -- The payload's gravity torque is not cancelled: Kp e = g_true - g_model (about 3 N m at
      -- this pose), so the stiffer Kp = 400 keeps the steady-state error near 1e-2 rad.
      params = { target = { -0.4, 1.2 }, q0 = { 0, 0 }, payload = 0.2, kp = 400 },
      message = "q should end within 2e-2 rad of q_d with an unmodelled 0.2 kg payload and Kp = 400",
      check = function(out, _, c)
        return osclab.expect.at_most(out.result.final_error, c.tolerance, "final error [rad]")
      end },
  },
}
