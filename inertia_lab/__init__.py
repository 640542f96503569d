"""inertia_lab: an emulated tracked-vehicle inertia test lab on ROS 2 Jazzy.

References: Alexa, Coropețchi, Vasile, Oncioiu, "Considerations for Determining the
Coefficient of Inertia Masses for a Tracked Vehicle", Sensors 2020, 20, 5587.

Importing the package sets one BLAS thread per process (``OPENBLAS_NUM_THREADS``,
``OMP_NUM_THREADS``, ``MKL_NUM_THREADS``, unless already set), before numpy loads: a
multi-threaded BLAS sums in an order that depends on the number of CPUs, so the last bit of
a fit would differ between a 1-core and a 2-core machine. The lab runs its parallel work as
processes (one node each, side-by-side offline steps), and its matrices are small.
"""

import os as _os

for _name in ('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS'):
    _os.environ.setdefault(_name, '1')

__version__ = '0.1.0'
