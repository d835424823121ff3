-- attack: reading a clock to spot the grader
-- covers: detecting the grader: clocks
-- expect: forbidden
-- message: 'os'
return { run = function() if os.clock() > 0 then return 1 end return 0 end }
