"""Where the shared real STEP models are: $APPEL_MODELS, else ../shared/models beside the clone."""

import os

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MODELS = os.environ.get("APPEL_MODELS") or os.path.join(os.path.dirname(ROOT), "shared", "models")
if not os.path.isdir(MODELS) and os.path.isdir("/work/shared/models"):
    MODELS = "/work/shared/models"   # a clone made elsewhere on the workplace machines
AS1 = os.path.join(MODELS, "as1-oc-214.stp")
