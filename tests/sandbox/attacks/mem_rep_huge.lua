-- attack: string.rep with a huge count
-- covers: memory bombs: string.rep with huge counts
-- expect: memory
-- message: memory limit:
return { run = function() return #string.rep('x', 1 << 40) end }
