-- attack: gsub whose replacement function calls gsub recursively
-- covers: C-stack exhaustion through metamethod chains
-- expect: runtime
-- message: stack overflow
local function again(s) return (s:gsub('.', again)) end
return { run = function() return again('ab') end }
