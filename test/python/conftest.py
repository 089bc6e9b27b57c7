"""Makes the shared tool module importable and tells the tests where the tools are."""
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "python"))
TOOLS_DIR = os.path.join(ROOT, "tools")
