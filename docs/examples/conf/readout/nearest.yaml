# The readout of mymodel.py as a group option: `readout=nearest`. Keys = MeanOfNearest's arguments.
_target_: mymodel.MeanOfNearest
k: 2
