# One value per muscle of one leg, Table 1 order.
float64 ip    # iliopsoas
float64 gm    # gluteus maximus
float64 bfs   # biceps femoris short head
float64 va    # vasti
float64 ta    # tibialis anterior
float64 so    # soleus
float64 rf    # rectus femoris
float64 bfl   # biceps femoris long head
float64 gc    # gastrocnemius
