"""quadroar-mj: the Quadroar low-Reynolds-number swimmer, as an exact resistive model and in MuJoCo."""

__version__ = "0.1.0"
