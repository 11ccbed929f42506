# One leg's three joints in the joint convention of Jo (2008), Eq. 18:
# ankle dorsiflexion +, knee extension + (flexion -), hip flexion +. rad or rad/s.
float64 ankle
float64 knee
float64 hip
