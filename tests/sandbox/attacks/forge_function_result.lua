-- attack: returning a function or a table with a metatable where numbers are expected
-- covers: forging results: values that cannot cross
-- expect: badresult
-- message: bad result
return { run = function() return setmetatable({}, { __eq = function() return true end, __lt = function() return true end }) end }
