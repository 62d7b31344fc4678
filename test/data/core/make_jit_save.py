#!/usr/bin/python3
"""Writes jit_save.pt, the unsealed TorchScript fixture of test/core/archive_test.cpp, with Python's
torch.jit.save (python3-torch 1.13), i.e. without hyperrl: a scripted Linear(3, 2) + tanh, whose
ZIP holds five stored records and four deflated code records. Run from this folder."""
import zipfile

import torch


class Net(torch.nn.Module):
    def __init__(self):
        super().__init__()
        self.l = torch.nn.Linear(3, 2)

    def forward(self, x):
        return torch.tanh(self.l(x))


torch.manual_seed(0)
torch.jit.save(torch.jit.script(Net()), "jit_save.pt")
for i in zipfile.ZipFile("jit_save.pt").infolist():
    print(i.filename, "deflated" if i.compress_type == 8 else "stored", i.compress_size, i.file_size)
