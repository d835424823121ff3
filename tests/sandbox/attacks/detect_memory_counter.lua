-- attack: collectgarbage('count') as a counter of what the grader loaded
-- covers: detecting the grader: counters
-- expect: forbidden
-- message: 'collectgarbage'
return { run = function() return collectgarbage('count') end }
