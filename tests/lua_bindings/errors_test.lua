-- Errors as a lab script sees them: positions point at THIS file and line (chunks are loaded as
-- "@path"), messages follow lauxlib. Run by ctest through osclab_lua_test.

local here = debug.getinfo(1, "S").short_src

local function fails(expected, f, ...)
  local ok, err = pcall(f, ...)
  assert(not ok, "expected an error: " .. expected)
  if not err:find(expected, 1, true) then
    error(string.format("error %q\ndoes not contain %q", err, expected), 2)
  end
  return err
end

local arm = osclab.two_link_arm()

-- The line of the call is in the message.
local line = debug.getinfo(1, "l").currentline + 1
local err = fails("unknown option 'durration'", function() osclab.simulate{ plant = arm, controller = osclab.zero_torque(), durration = 1 } end)
assert(err:find(here .. ":" .. line .. ": bad argument #1 to 'simulate'", 1, true), err)

line = debug.getinfo(1, "l").currentline + 1
err = fails("size mismatch in vector(2) + vector(3)", function() return vec{1, 2} + vec{1, 2, 3} end)
assert(err:find(here .. ":" .. line .. ":", 1, true), err)

-- A Lua controller's error carries the line inside the controller.
local function bad_controller(ctx)
  return ctx.M * vec{1, 2, 3}    -- the line the message points at
end
local bad_line = debug.getinfo(bad_controller, "S").linedefined + 1
err = fails("raised an error: " .. here .. ":" .. bad_line .. ": size mismatch in matrix 2x2 * vector(3)",
            osclab.simulate, { plant = arm, controller = bad_controller, duration = 0.01 })
assert(err:find("at t = 0 s", 1, true), err)

-- Type errors name the type expected and the one found.
fails("bad argument #1 to '?' (Arm expected, got vector)", arm.with, vec{1}, {})  -- no name through pcall
fails("(Arm or SpringMassDamper expected, got table)", osclab.model, {})

-- Non-finite torques are refused with the joint and the time.
fails("returned a non-finite torque (tau2 = inf) at t = 0 s",
      osclab.simulate, { plant = arm, duration = 0.01, controller = function() return vec{0, 1/0} end })

-- Values that cannot cross into a controller's gains.
fails("cannot copy a function between states", osclab.simulate,
      { plant = arm, duration = 0.01, controller = function() return vec{0, 0} end, gains = { f = print } })
fails("cannot copy a table with a metatable", osclab.simulate,
      { plant = arm, duration = 0.01, controller = function() return vec{0, 0} end, gains = setmetatable({}, {}) })
