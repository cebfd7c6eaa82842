# Building styles the reasoner was not tuned on (reasonnav.sim.generator STYLES): label formats
# (B214, B-214, 2-114, 3.027, 3027A, Room 12), descending / odd-even / U-loop numbering, no signs,
# an elevator in a lobby at the end of a wing, people who know little; sizes small (16 rooms),
# about 80 m (40 rooms), 200+ rooms and 3 floors (goal on another floor).
#
# FIXED SPLIT (docs/benchmark.md): tasks d01-d26 use generator seeds 1001-1026 and are the
# development set (look at these episodes when changing the reasoner); tasks r01-r26 use seeds
# 2001-2026, the same styles and sizes, and were the first held-out report set (reported twice;
# after their failures were read, one rule came from one of them, so they are no longer unseen);
# tasks t01-t26 use seeds 3001-3026 and are the report set now: no rule is tuned on them, report
# their figures. Do not move a task between the ranges. The department tasks (25, 26) have
# staff-name goals (the staff member farthest from the start, on another floor for 3 floors): the
# directory gives room and department, department signs give the way.
name: styles
# Time-limit rule (reasonnav.evaluation.scaled_time_limit, docs/benchmark.md): 900 s per 100 m of
# shortest path, never less than 900 s; the tables also give the successes within 900 s.
time_limit_scale_m: 100
tasks:
  # development split, seeds 1001-1026
  - {id: d01, world: "generate:seed=1001,rooms=16,floors=1,style=letters", goal: "auto-far"}  # letters, small
  - {id: d02, world: "generate:seed=1002,rooms=40,floors=1,style=letters", goal: "auto-far"}  # letters, 80m
  - {id: d03, world: "generate:seed=1003,rooms=40,floors=1,style=dashed", goal: "auto-far"}  # dashed, 80m
  - {id: d04, world: "generate:seed=1004,rooms=60,floors=3,wings=1,style=dashed", goal: "auto-other-floor"}  # dashed, 3floors
  - {id: d05, world: "generate:seed=1005,rooms=16,floors=1,style=blocks", goal: "auto-far"}  # blocks, small
  - {id: d06, world: "generate:seed=1006,rooms=210,floors=1,style=blocks", goal: "auto-far"}  # blocks, 200
  - {id: d07, world: "generate:seed=1007,rooms=40,floors=1,style=dotted", goal: "auto-far"}  # dotted, 80m
  - {id: d08, world: "generate:seed=1008,rooms=60,floors=3,wings=1,style=dotted", goal: "auto-other-floor"}  # dotted, 3floors
  - {id: d09, world: "generate:seed=1009,rooms=16,floors=1,style=suffix", goal: "auto-far"}  # suffix, small
  - {id: d10, world: "generate:seed=1010,rooms=40,floors=1,style=suffix", goal: "auto-far"}  # suffix, 80m
  - {id: d11, world: "generate:seed=1011,rooms=16,floors=1,style=rooms", goal: "auto-far"}  # rooms, small
  - {id: d12, world: "generate:seed=1012,rooms=40,floors=1,style=rooms", goal: "auto-far"}  # rooms, 80m
  - {id: d13, world: "generate:seed=1013,rooms=40,floors=1,style=descending", goal: "auto-far"}  # descending, 80m
  - {id: d14, world: "generate:seed=1014,rooms=210,floors=1,style=descending", goal: "auto-far"}  # descending, 200
  - {id: d15, world: "generate:seed=1015,rooms=16,floors=1,style=oddeven", goal: "auto-far"}  # oddeven, small
  - {id: d16, world: "generate:seed=1016,rooms=40,floors=1,style=oddeven", goal: "auto-far"}  # oddeven, 80m
  - {id: d17, world: "generate:seed=1017,rooms=40,floors=1,style=uwings", goal: "auto-far"}  # uwings, 80m
  - {id: d18, world: "generate:seed=1018,rooms=210,floors=1,style=uwings", goal: "auto-far"}  # uwings, 200
  - {id: d19, world: "generate:seed=1019,rooms=16,floors=1,style=nosigns", goal: "auto-far"}  # nosigns, small
  - {id: d20, world: "generate:seed=1020,rooms=40,floors=1,style=nosigns", goal: "auto-far"}  # nosigns, 80m
  - {id: d21, world: "generate:seed=1021,rooms=60,floors=3,wings=1,style=lobby", goal: "auto-other-floor"}  # lobby, 3floors
  - {id: d22, world: "generate:seed=1022,rooms=120,floors=3,style=lobby", goal: "auto-other-floor"}  # lobby, 3floors-big
  - {id: d23, world: "generate:seed=1023,rooms=40,floors=1,style=partial", goal: "auto-far"}  # partial, 80m
  - {id: d24, world: "generate:seed=1024,rooms=60,floors=3,wings=1,style=partial", goal: "auto-other-floor"}  # partial, 3floors
  - {id: d25, world: "generate:seed=1025,rooms=40,floors=1,style=departments", goal: "Dr. Rossi"}  # departments, 80m
  - {id: d26, world: "generate:seed=1026,rooms=60,floors=3,wings=1,style=departments", goal: "Dr. Kim"}  # departments, 3floors
  # report split, seeds 2001-2026
  - {id: r01, world: "generate:seed=2001,rooms=16,floors=1,style=letters", goal: "auto-far"}  # letters, small
  - {id: r02, world: "generate:seed=2002,rooms=40,floors=1,style=letters", goal: "auto-far"}  # letters, 80m
  - {id: r03, world: "generate:seed=2003,rooms=40,floors=1,style=dashed", goal: "auto-far"}  # dashed, 80m
  - {id: r04, world: "generate:seed=2004,rooms=60,floors=3,wings=1,style=dashed", goal: "auto-other-floor"}  # dashed, 3floors
  - {id: r05, world: "generate:seed=2005,rooms=16,floors=1,style=blocks", goal: "auto-far"}  # blocks, small
  - {id: r06, world: "generate:seed=2006,rooms=210,floors=1,style=blocks", goal: "auto-far"}  # blocks, 200
  - {id: r07, world: "generate:seed=2007,rooms=40,floors=1,style=dotted", goal: "auto-far"}  # dotted, 80m
  - {id: r08, world: "generate:seed=2008,rooms=60,floors=3,wings=1,style=dotted", goal: "auto-other-floor"}  # dotted, 3floors
  - {id: r09, world: "generate:seed=2009,rooms=16,floors=1,style=suffix", goal: "auto-far"}  # suffix, small
  - {id: r10, world: "generate:seed=2010,rooms=40,floors=1,style=suffix", goal: "auto-far"}  # suffix, 80m
  - {id: r11, world: "generate:seed=2011,rooms=16,floors=1,style=rooms", goal: "auto-far"}  # rooms, small
  - {id: r12, world: "generate:seed=2012,rooms=40,floors=1,style=rooms", goal: "auto-far"}  # rooms, 80m
  - {id: r13, world: "generate:seed=2013,rooms=40,floors=1,style=descending", goal: "auto-far"}  # descending, 80m
  - {id: r14, world: "generate:seed=2014,rooms=210,floors=1,style=descending", goal: "auto-far"}  # descending, 200
  - {id: r15, world: "generate:seed=2015,rooms=16,floors=1,style=oddeven", goal: "auto-far"}  # oddeven, small
  - {id: r16, world: "generate:seed=2016,rooms=40,floors=1,style=oddeven", goal: "auto-far"}  # oddeven, 80m
  - {id: r17, world: "generate:seed=2017,rooms=40,floors=1,style=uwings", goal: "auto-far"}  # uwings, 80m
  - {id: r18, world: "generate:seed=2018,rooms=210,floors=1,style=uwings", goal: "auto-far"}  # uwings, 200
  - {id: r19, world: "generate:seed=2019,rooms=16,floors=1,style=nosigns", goal: "auto-far"}  # nosigns, small
  - {id: r20, world: "generate:seed=2020,rooms=40,floors=1,style=nosigns", goal: "auto-far"}  # nosigns, 80m
  - {id: r21, world: "generate:seed=2021,rooms=60,floors=3,wings=1,style=lobby", goal: "auto-other-floor"}  # lobby, 3floors
  - {id: r22, world: "generate:seed=2022,rooms=120,floors=3,style=lobby", goal: "auto-other-floor"}  # lobby, 3floors-big
  - {id: r23, world: "generate:seed=2023,rooms=40,floors=1,style=partial", goal: "auto-far"}  # partial, 80m
  - {id: r24, world: "generate:seed=2024,rooms=60,floors=3,wings=1,style=partial", goal: "auto-other-floor"}  # partial, 3floors
  - {id: r25, world: "generate:seed=2025,rooms=40,floors=1,style=departments", goal: "Dr. Larsen"}  # departments, 80m
  - {id: r26, world: "generate:seed=2026,rooms=60,floors=3,wings=1,style=departments", goal: "Dr. Mendes"}  # departments, 3floors
  # second report split, seeds 3001-3026 (made after the first report split's failures were read)
  - {id: t01, world: "generate:seed=3001,rooms=16,floors=1,style=letters", goal: "auto-far"}  # letters, small
  - {id: t02, world: "generate:seed=3002,rooms=40,floors=1,style=letters", goal: "auto-far"}  # letters, 80m
  - {id: t03, world: "generate:seed=3003,rooms=40,floors=1,style=dashed", goal: "auto-far"}  # dashed, 80m
  - {id: t04, world: "generate:seed=3004,rooms=60,floors=3,wings=1,style=dashed", goal: "auto-other-floor"}  # dashed, 3floors
  - {id: t05, world: "generate:seed=3005,rooms=16,floors=1,style=blocks", goal: "auto-far"}  # blocks, small
  - {id: t06, world: "generate:seed=3006,rooms=210,floors=1,style=blocks", goal: "auto-far"}  # blocks, 200
  - {id: t07, world: "generate:seed=3007,rooms=40,floors=1,style=dotted", goal: "auto-far"}  # dotted, 80m
  - {id: t08, world: "generate:seed=3008,rooms=60,floors=3,wings=1,style=dotted", goal: "auto-other-floor"}  # dotted, 3floors
  - {id: t09, world: "generate:seed=3009,rooms=16,floors=1,style=suffix", goal: "auto-far"}  # suffix, small
  - {id: t10, world: "generate:seed=3010,rooms=40,floors=1,style=suffix", goal: "auto-far"}  # suffix, 80m
  - {id: t11, world: "generate:seed=3011,rooms=16,floors=1,style=rooms", goal: "auto-far"}  # rooms, small
  - {id: t12, world: "generate:seed=3012,rooms=40,floors=1,style=rooms", goal: "auto-far"}  # rooms, 80m
  - {id: t13, world: "generate:seed=3013,rooms=40,floors=1,style=descending", goal: "auto-far"}  # descending, 80m
  - {id: t14, world: "generate:seed=3014,rooms=210,floors=1,style=descending", goal: "auto-far"}  # descending, 200
  - {id: t15, world: "generate:seed=3015,rooms=16,floors=1,style=oddeven", goal: "auto-far"}  # oddeven, small
  - {id: t16, world: "generate:seed=3016,rooms=40,floors=1,style=oddeven", goal: "auto-far"}  # oddeven, 80m
  - {id: t17, world: "generate:seed=3017,rooms=40,floors=1,style=uwings", goal: "auto-far"}  # uwings, 80m
  - {id: t18, world: "generate:seed=3018,rooms=210,floors=1,style=uwings", goal: "auto-far"}  # uwings, 200
  - {id: t19, world: "generate:seed=3019,rooms=16,floors=1,style=nosigns", goal: "auto-far"}  # nosigns, small
  - {id: t20, world: "generate:seed=3020,rooms=40,floors=1,style=nosigns", goal: "auto-far"}  # nosigns, 80m
  - {id: t21, world: "generate:seed=3021,rooms=60,floors=3,wings=1,style=lobby", goal: "auto-other-floor"}  # lobby, 3floors
  - {id: t22, world: "generate:seed=3022,rooms=120,floors=3,style=lobby", goal: "auto-other-floor"}  # lobby, 3floors-big
  - {id: t23, world: "generate:seed=3023,rooms=40,floors=1,style=partial", goal: "auto-far"}  # partial, 80m
  - {id: t24, world: "generate:seed=3024,rooms=60,floors=3,wings=1,style=partial", goal: "auto-other-floor"}  # partial, 3floors
  - {id: t25, world: "generate:seed=3025,rooms=40,floors=1,style=departments", goal: "Dr. Silva"}  # departments, 80m
  - {id: t26, world: "generate:seed=3026,rooms=60,floors=3,wings=1,style=departments", goal: "Dr. Larsen"}  # departments, 3floors
