"""`import pbvr` next to ParaView's vtk: the class is a vtkVolumeMapper and every
setting round-trips through the wrapping."""
import os
import subprocess
import sys
import unittest

from vtkmodules.vtkCommonCore import vtkCommand
from vtkmodules.vtkRenderingVolume import vtkVolumeMapper

import pbvr

Mapper = pbvr.vtkPredictionBufferVolumeMapper


class TestPythonImport(unittest.TestCase):
    def setUp(self):
        self.mapper = Mapper()
        self.errors = []
        # An observer takes the error instead of the output window, so refusals are checked.
        self.mapper.AddObserver(vtkCommand.ErrorEvent, lambda obj, ev: self.errors.append(ev))

    def test_is_a_vtk_volume_mapper(self):
        # Fails when pbvr was built against another VTK than the `vtk` beside it: the base
        # class would then be a different Python type.
        self.assertTrue(issubclass(Mapper, vtkVolumeMapper))
        self.assertTrue(self.mapper.IsA("vtkVolumeMapper"))
        self.assertEqual(self.mapper.GetClassName(), "vtkPredictionBufferVolumeMapper")
        stats = self.mapper.GetLastFrameStatistics()
        self.assertIsInstance(stats, pbvr.vtkPredictionBufferFrameStatistics)
        self.assertEqual(stats.GetFrameKind(), "none")
        self.assertEqual(stats.GetFrameIndex(), 0)

    def test_defaults(self):
        m = self.mapper
        self.assertEqual(
            (m.GetPredictionEnabled(), m.GetFullRefreshInterval(), m.GetKappaMin(), m.GetKappaMax(),
             m.GetBrickSize(), m.GetRefinementIterations(), m.GetNormalOrder(), m.GetIntersectionMode(),
             m.GetBackend(), m.GetNumberOfThreads(), m.GetMaximumPredictionAngle(), m.GetRetraverseLostHits(),
             m.GetSearchNeighbourDepths(), m.GetPredictor()),
            (True, 20, 0.3, 0.4, 8, 3, 2, Mapper.EXACT, Mapper.AUTO, 0, 30.0, True, True, Mapper.ADAPTIVE))

    def test_cpu_code(self):
        # The x86-64-v3 copy runs where the build has it and the processor has its
        # instructions (those of Haswell and later; listed here as /proc/cpuinfo names them).
        code = Mapper.GetCpuCode()
        self.assertIn(code, ("baseline", "x86-64-v3"))
        try:
            flags = next(line for line in open("/proc/cpuinfo") if line.startswith("flags")).split()
        except (OSError, StopIteration):
            flags = []
        v3 = {"avx", "avx2", "bmi1", "bmi2", "fma", "f16c", "movbe", "abm"}
        if os.environ.get("PBVR_BUILD_HAS_CPU_V3") != "1":
            self.assertEqual(code, "baseline")
        elif v3 <= set(flags):
            self.assertEqual(code, "x86-64-v3")
        # PBVR_CPU_CODE=baseline asks for the baseline copy (in a process of its own: the
        # choice is made once).
        ask = "import pbvr; print(pbvr.vtkPredictionBufferVolumeMapper.GetCpuCode())"
        out = subprocess.run([sys.executable, "-c", ask], env=dict(os.environ, PBVR_CPU_CODE="baseline"),
                             capture_output=True, text=True, check=True).stdout.split()
        self.assertEqual(out[-1:], ["baseline"])

    def test_minimum_samples_per_hit(self):
        # A bracket's 2 ends, the bisections and the gradient's 6 (order 2) or 12 (order 4).
        m = self.mapper
        self.assertEqual(m.GetMinimumSamplesPerHit(), 2 + 3 + 6)
        m.SetRefinementIterations(9)
        m.SetNormalOrder(4)
        self.assertEqual(m.GetMinimumSamplesPerHit(), 2 + 9 + 12)

    def test_settings_round_trip(self):
        m = self.mapper
        for name, value in [
            ("PredictionEnabled", False),
            ("FullRefreshInterval", 7),
            ("KappaMin", 0.05),
            ("KappaMax", 0.75),
            ("BrickSize", 16),
            ("RefinementIterations", 9),
            ("NormalOrder", 4),
            ("IntersectionMode", Mapper.LINEAR),
            ("Backend", Mapper.CPU),
            ("NumberOfThreads", 3),
            ("MaximumPredictionAngle", 25.5),
            ("RetraverseLostHits", False),
            ("SearchNeighbourDepths", False),
        ]:
            getattr(m, "Set" + name)(value)
            self.assertEqual(getattr(m, "Get" + name)(), value, name)
        m.PredictionEnabledOn()
        self.assertTrue(m.GetPredictionEnabled())
        m.SetIntersectionModeToExact()
        self.assertEqual(m.GetIntersectionMode(), Mapper.EXACT)
        m.SetBackendToCUDA()
        self.assertEqual(m.GetBackend(), Mapper.CUDA)
        m.SetBackendToAuto()
        self.assertEqual(m.GetBackend(), Mapper.AUTO)
        self.assertEqual(self.errors, [])

    def test_normal_order_three_is_refused(self):
        m = self.mapper
        m.SetNormalOrder(4)
        mtime = m.GetMTime()
        m.SetNormalOrder(3)
        self.assertEqual(m.GetNormalOrder(), 4)
        self.assertEqual(len(self.errors), 1)
        self.assertEqual(m.GetMTime(), mtime)
        m.SetNormalOrder(2)
        self.assertEqual(m.GetNormalOrder(), 2)

    def test_clamped_settings(self):
        m = self.mapper
        m.SetFullRefreshInterval(0)
        self.assertEqual(m.GetFullRefreshInterval(), 1)
        m.SetRefinementIterations(100)
        self.assertEqual(m.GetRefinementIterations(), 30)
        m.SetMaximumPredictionAngle(-5.0)
        self.assertEqual(m.GetMaximumPredictionAngle(), 0.0)
        m.SetBackend(7)
        self.assertEqual(m.GetBackend(), Mapper.CUDA)

    def test_print_self_mentions_each_setting(self):
        m = self.mapper
        m.SetFullRefreshInterval(7)
        m.SetBrickSize(16)
        m.SetNormalOrder(4)
        m.SetIntersectionModeToLinear()
        m.SetBackendToCPU()
        m.SetMaximumPredictionAngle(25.5)
        text = str(m)
        for line in ["PredictionEnabled: 1", "FullRefreshInterval: 7", "KappaMin: 0.3", "KappaMax: 0.4",
                     "BrickSize: 16", "RefinementIterations: 3", "NormalOrder: 4", "IntersectionMode: linear",
                     "Backend: cpu", "NumberOfThreads: 0", "MaximumPredictionAngle: 25.5",
                     "RetraverseLostHits: 1", "SearchNeighbourDepths: 1"]:
            self.assertIn(line, text)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
