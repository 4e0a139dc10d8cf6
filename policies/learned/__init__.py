"""HTP's learned modules: frames with perception labels (`collect`), the networks (`models`), their
training (`train`) and the shipped checkpoints they load by name (`checkpoints`)."""
