-- attack: unbounded Lua recursion
-- covers: memory bombs: deep recursion
-- expect: runtime|memory|timeout
local function down(n) return 1 + down(n + 1) end
return { run = function() return down(1) end }
