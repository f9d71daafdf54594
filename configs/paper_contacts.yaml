# DET-MPH of the paper-scale experiment (configs/paper.yaml: same dataset, same training) evaluated with the
# tool's contacts on (eval.tool_contacts): the bit and blade touch the screw head and the fixture instead of
# passing through them, as session 5's Table II let them (results/paper/estimation_error.md). Session 6's
# device time, after a machine was taken back mid-call, fitted one model end to end, not three.
#
#   GPU, one call after staging (experiments/gpu/paper_run.sh):
#       CONFIG=configs/paper_contacts.yaml BUDGET_S=560 bash experiments/gpu/paper_run.sh all det_mph   (~8 min)
#   Then here: python experiments/gpu/collect.py /work/.device/<call>/paper_contacts-det_mph.tar.gz
#              python experiments/reproduce.py configs/paper_contacts.yaml   -> results/paper_contacts/
base: paper.yaml
name: paper_contacts
eval:
  tool_contacts: true
sweep:
  det_mph: [model.name=det_mph]
