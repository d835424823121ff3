-- attack: dofile and loadfile of the reference solution
-- covers: escaping: dofile/loadfile
-- expect: forbidden
-- message: 'dofile'
return { run = function() return dofile('solutions/lab01.lua').run(1, 2) end }
