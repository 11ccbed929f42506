# The spinal pattern generator's five pulses u_PG,1..5 (Eq. 13) and the cortical voluntary
# pulse u_p (Eq. 27, before its delay T_sp) of one leg.
float64 u1
float64 u2
float64 u3
float64 u4
float64 u5
float64 voluntary
